#include "cylcast/cylcast.h"

namespace cylcast::api {

const char *version() {
    return CYLCAST_VERSION;
}

}  // namespace cylcast::api
