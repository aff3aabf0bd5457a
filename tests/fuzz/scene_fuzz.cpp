// libFuzzer's entry point: bytes -> parse_scene -> prepare_scene, the path from a
// scene file to what both backends read. An InputError is the right answer to bad
// bytes; any other exception escapes, and like a crash, a sanitizer report, a leak or a
// timeout it is a finding. So is a file on which simdjson's fast path and nlohmann, the
// loader's second opinion, disagree, and one that the loader reads differently, or
// rejects with another message, when it cuts the cylinders array into chunks (at a
// size taken from the input, so that every cut is tried). Built by scripts/fuzz.sh
// (-DCYLCAST_FUZZ=ON).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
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

bool same(const glm::vec3 &a, const glm::vec3 &b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same(const cylcast::Scene &a, const cylcast::Scene &b) {
    const auto same_cylinder = [](const cylcast::CylinderDesc &x, const cylcast::CylinderDesc &y) {
        return same(x.base, y.base) && same(x.top, y.top) && std::memcmp(&x.radius, &y.radius, 4) == 0 &&
               same(x.color, y.color) && x.caps == y.caps;
    };
    const auto same_light = [](const cylcast::LightDesc &x, const cylcast::LightDesc &y) {
        return same(x.direction, y.direction) && same(x.color, y.color);
    };
    return same(a.camera.eye, b.camera.eye) && same(a.camera.target, b.camera.target) &&
           same(a.camera.up, b.camera.up) && std::memcmp(&a.camera.fov_degrees, &b.camera.fov_degrees, 4) == 0 &&
           a.image.width == b.image.width && a.image.height == b.image.height && a.image.spp == b.image.spp &&
           same(a.background, b.background) && std::memcmp(&a.ambient, &b.ambient, 4) == 0 &&
           a.shadows == b.shadows && std::equal(a.lights.begin(), a.lights.end(), b.lights.begin(), b.lights.end(), same_light) &&
           std::equal(a.cylinders.begin(), a.cylinders.end(), b.cylinders.begin(), b.cylinders.end(), same_cylinder);
}

// The outcome of a parse: the scene, or the message.
struct Outcome {
    std::optional<cylcast::Scene> scene;
    std::string message;
};

Outcome parse(std::string_view text, const cylcast::ParseOptions &options) {
    try {
        return {cylcast::parse_scene(text, "fuzz.json", options), {}};
    } catch (const cylcast::InputError &error) {
        return {std::nullopt, error.what()};
    }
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
    const Outcome whole = parse(text, {.threads = 1, .chunk_bytes = SIZE_MAX});
    const Outcome chunked = parse(text, {.threads = 1, .chunk_bytes = 1 + size % 251});
    if (whole.message != chunked.message || whole.scene.has_value() != chunked.scene.has_value()) std::abort();
    if (!whole.scene) {
        // "invalid JSON" for a text nlohmann finds valid is simdjson's fallback message:
        // a valid file the loader no longer reads as it did.
        if (whole.message.starts_with("fuzz.json: invalid JSON: ") && valid(text)) std::abort();
        return 0;
    }
    if (!same(*whole.scene, *chunked.scene)) std::abort();
    if (!valid(text)) std::abort();
    if (!usable(cylcast::prepare_scene(*whole.scene))) std::abort();
    return 0;
}
