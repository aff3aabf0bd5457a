// The boundary of the public API: the renderer's own exceptions become the public
// ones (include/cylcast/error.h) with the same messages; a front end's own exception,
// thrown from one of its callbacks, passes through as it is.
#pragma once

#include <utility>

#include "cylcast/error.h"
#include "util/error.h"

namespace cylcast::api {

template <class Work>
auto guarded(Work &&work) -> decltype(work()) {
    try {
        return std::forward<Work>(work)();
    } catch (const cylcast::Cancelled &e) {
        throw Cancelled(e.what());
    } catch (const cylcast::NoDeviceError &e) {
        throw NoDeviceError(e.what());
    } catch (const cylcast::RenderError &e) {
        throw RenderError(e.what());
    } catch (const cylcast::InputError &e) {
        throw InputError(e.what());
    }
}

}  // namespace cylcast::api
