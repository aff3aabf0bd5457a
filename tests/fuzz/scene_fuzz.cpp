// libFuzzer's entry point: bytes -> parse_scene -> prepare_scene, the path from a
// scene file to what both backends read. An InputError is the right answer to bad
// bytes; any other exception escapes, and like a crash, a sanitizer report, a leak or a
// timeout it is a finding. So is a file on which simdjson's fast path and nlohmann, the
// loader's second opinion, disagree. Built by scripts/fuzz.sh (-DCYLCAST_FUZZ=ON).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "render/frame_setup.h"
#include "scene/json_diagnosis.h"
#include "scene/scene_file.h"
#include "util/error.h"

namespace {

bool finite(const glm::vec3 &v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// What the kernel takes for granted in every scene the loader accepts: finite rays, and
// unit axes of positive height. A scene that breaks it is a finding too.
bool usable(const cylcast::DeviceScene &device) {
    const cylcast::kernel::CameraRays &camera = device.frame.camera;
    if (!finite(camera.eye) || !finite(camera.corner) || !finite(camera.step_x) || !finite(camera.step_y)) return false;
    for (const cylcast::kernel::Cylinder &cylinder : device.cylinders)
        if (!finite(cylinder.axis) || !(cylinder.height > 0) || !std::isfinite(cylinder.height)) return false;
    for (const cylcast::kernel::Light &light : device.lights)
        if (!finite(light.to_light)) return false;
    return true;
}

// nlohmann's verdict, the loader's second opinion: valid JSON without duplicate keys.
bool valid(std::string_view text) {
    try {
        cylcast::check_json(text, "fuzz.json");
        return true;
    } catch (const cylcast::InputError &) {
        return false;
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char *>(data), size);
    cylcast::Scene scene;
    try {
        scene = cylcast::parse_scene(text, "fuzz.json");
    } catch (const cylcast::InputError &error) {
        // "invalid JSON" for a text nlohmann finds valid is simdjson's fallback message:
        // a valid file the loader no longer reads as it did.
        if (std::string_view(error.what()).starts_with("fuzz.json: invalid JSON: ") && valid(text))
            std::abort();
        return 0;
    }
    if (!valid(text)) std::abort();
    if (!usable(cylcast::prepare_scene(scene))) std::abort();
    return 0;
}
