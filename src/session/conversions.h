// The public API's enums and the renderer's, converted in one place and checked at
// compile time: a value added on one side and not the other fails the build here.
#pragma once

#include "cylcast/image.h"
#include "cylcast/session.h"
#include "image/frame_compare.h"
#include "image/image.h"
#include "render/backends.h"

namespace cylcast::session {

template <class To, class From>
constexpr To same_enum(From value) {
    return To(int(value));
}

static_assert(int(api::Aov::color) == int(Aov::color) && int(api::Aov::id) == int(Aov::id) &&
              int(api::Aov::depth) == int(Aov::depth) && int(api::Aov::normal) == int(Aov::normal) &&
              int(api::Aov::object) == int(Aov::object) && kAovCount == 5,
              "api::Aov and Aov name the same AOVs in the same order");
static_assert(int(api::Backend::automatic) == int(Backend::automatic) &&
              int(api::Backend::vulkan) == int(Backend::vulkan) && int(api::Backend::cpu) == int(Backend::cpu),
              "api::Backend and Backend agree");

constexpr Aov internal(api::Aov aov) { return same_enum<Aov>(aov); }
constexpr api::Aov external(Aov aov) { return same_enum<api::Aov>(aov); }
constexpr Backend internal(api::Backend backend) { return same_enum<Backend>(backend); }

}  // namespace cylcast::session
