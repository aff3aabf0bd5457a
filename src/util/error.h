// The two kinds of failure the command line tells apart by exit code.
#pragma once

#include <stdexcept>
#include <string>

namespace cylcast {

// The user's input is wrong: a scene file, an image, a flag. Exit code 2. The message
// names the file, the field and the value: "scene.json: cylinders[3].radius must be > 0, got -1".
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The input was fine but rendering failed: a Vulkan call, a device, the file system. Exit code 3.
struct RenderError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// This machine cannot run Vulkan at all: no loader, no driver, no device that can
// compute. `--backend auto` renders on the CPU instead; anything else is exit code 3.
struct NoDeviceError : RenderError {
    using RenderError::RenderError;
};

// The user stopped the render (Ctrl-C, or SIGTERM): nothing is written. Exit code
// 128 + the signal, as a shell reports a process the signal ended: 130 for Ctrl-C.
struct Cancelled : std::runtime_error {
    Cancelled() : std::runtime_error("interrupted; no file written") {}
    explicit Cancelled(const std::string &what) : std::runtime_error(what) {}  // what was written after all
};

}  // namespace cylcast
