// The failures cylcast tells apart: what the command line maps to exit codes, and
// what the library throws, with the same messages.
#pragma once

#include <stdexcept>
#include <string>

#include "cylcast/export.h"

namespace cylcast::api {

// The user's input is wrong: a scene file, an image, a flag, an array. Exit code 2. The
// message names the file, the field and the value: "scene.json: cylinders[3].radius must be > 0, got -1".
struct CYLCAST_API InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// The input was fine but rendering failed: a Vulkan call, a device, the file system. Exit code 3.
struct CYLCAST_API RenderError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// This machine cannot run Vulkan at all: no loader, no driver, no device that can
// compute. Backend::automatic renders on the CPU instead; anything else is exit code 3.
struct CYLCAST_API NoDeviceError : RenderError {
    using RenderError::RenderError;
};

// The user stopped the render (Ctrl-C, SIGTERM, or a cancel flag): nothing is written.
// Exit code 128 + the signal, as a shell reports a process the signal ended: 130 for Ctrl-C.
struct CYLCAST_API Cancelled : std::runtime_error {
    Cancelled() : std::runtime_error("interrupted; no file written") {}
    explicit Cancelled(const std::string &what) : std::runtime_error(what) {}  // what was written after all
};

}  // namespace cylcast::api
