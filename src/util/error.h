// The failures cylcast tells apart inside: what the session turns into the public
// API's exceptions (include/cylcast/error.h, with the same messages) and the command
// line into exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace cylcast {

// The user's input is wrong: a scene file, an image, a flag, an array. The message
// names the file, the field and the value: "scene.json: cylinders[3].radius must be > 0, got -1".
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The input was fine but rendering failed: a Vulkan call, a device, the file system.
struct RenderError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// This machine cannot run Vulkan at all: no loader, no driver, no device that can
// compute. Backend::automatic renders on the CPU instead.
struct NoDeviceError : RenderError {
    using RenderError::RenderError;
};

// The render was stopped (Ctrl-C, SIGTERM, or a cancel flag): nothing is written.
struct Cancelled : std::runtime_error {
    Cancelled() : std::runtime_error("interrupted; no file written") {}
    explicit Cancelled(const std::string &what) : std::runtime_error(what) {}  // what was written after all
};

}  // namespace cylcast
