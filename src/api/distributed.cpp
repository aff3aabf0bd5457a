#include "cylcast/distributed.h"

#include "cylcast/scene.h"
#include "api/guard.h"
#include "util/error.h"

namespace cylcast::api {

// A placeholder until the scene split's library side lands (it replaces this file),
// so that cylcast-mpi's --split scene links and says so.
Scene split_scene(const Scene &, Exchange &) {
    return guarded([]() -> Scene { throw cylcast::RenderError("--split scene is not implemented yet"); });
}

}  // namespace cylcast::api
