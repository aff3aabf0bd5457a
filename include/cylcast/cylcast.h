// cylcast as a library: a scene from arrays or from any file `cylcast render` reads
// (scene.h), rendered in a session on the CPU or with Vulkan to the AOV images or to
// files, as the command line does (session.h, image.h), the CPU/GPU comparison of
// `cylcast check`, and the rest of what the command line does (tools.h). Errors are
// the exceptions of error.h, with the command line's messages. docs/library.md has
// examples. The API is in cylcast::api; the rest of namespace cylcast is the
// renderer's inside, which the library does not export.
#pragma once

#include "cylcast/distributed.h"
#include "cylcast/error.h"
#include "cylcast/export.h"
#include "cylcast/image.h"
#include "cylcast/scene.h"
#include "cylcast/session.h"
#include "cylcast/tools.h"

namespace cylcast::api {

CYLCAST_API const char *version();  // "1.0.0"

}  // namespace cylcast::api
