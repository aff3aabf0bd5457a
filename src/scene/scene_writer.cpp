#include "scene/scene_writer.h"

#include <charconv>
#include <cstring>
#include <type_traits>

#include "util/output_file.h"
#include "util/error.h"

namespace cylcast {
namespace {

// The shortest text that reads back as `x` the loader's way: parsed as a double, then
// rounded to float. The shortest float text nearly always does; where that double
// rounding could land elsewhere, the double's own shortest text is exact.
void append_number(std::string &out, float x) {
    char text[32];
    char *end = std::to_chars(text, text + sizeof text, x).ptr;
    double back = 0;
    std::from_chars(text, end, back);
    const float read = float(back);
    if (std::memcmp(&read, &x, sizeof x) != 0) end = std::to_chars(text, text + sizeof text, double(x)).ptr;
    out.append(text, end);
}

void append_vec3(std::string &out, const glm::vec3 &v) {
    out += '[';
    for (int i = 0; i < 3; ++i) {
        if (i > 0) out += ", ";
        append_number(out, v[i]);
    }
    out += ']';
}

// `"key": value`, after a comma unless it is the object's first member.
template <class Value>
void append_member(std::string &out, const char *key, const Value &value, bool first = false) {
    out += first ? "\"" : ", \"";
    out += key;
    out += "\": ";
    if constexpr (std::is_same_v<Value, glm::vec3>) append_vec3(out, value);
    else if constexpr (std::is_same_v<Value, bool>) out += value ? "true" : "false";
    else if constexpr (std::is_same_v<Value, float>) append_number(out, value);
    else out += value;
}

void append_camera(std::string &out, const CameraDesc &c) {
    out += "  \"camera\": {";
    append_member(out, "eye", c.eye, true);
    append_member(out, "target", c.target);
    append_member(out, "up", c.up);
    if (c.projection == Projection::orthographic) {
        append_member(out, "projection", "\"orthographic\"");
        append_member(out, "height", c.height);
    } else {
        append_member(out, "fov", c.fov_degrees);
    }
    out += "},\n";
}

void append_lights(std::string &out, const std::vector<LightDesc> &lights) {
    out += "  \"lights\": [";
    for (std::size_t i = 0; i < lights.size(); ++i) {
        out += i == 0 ? "\n    {" : ",\n    {";
        const LightDesc &l = lights[i];
        if (l.positional) {
            append_member(out, "position", l.position, true);
            if (l.falloff == Falloff::inverse_square) append_member(out, "falloff", "\"inverse_square\"");
        } else {
            append_member(out, "direction", l.direction, true);
        }
        append_member(out, "color", l.color);
        if (lights[i].space == LightSpace::camera) append_member(out, "space", "\"camera\"");
        out += '}';
    }
    out += lights.empty() ? "],\n" : "\n  ],\n";
}

void append_cylinder(std::string &out, const CylinderDesc &c) {
    out += '{';
    append_member(out, "base", c.base, true);
    append_member(out, "top", c.top);
    append_member(out, "radius", c.radius);
    append_member(out, "color", c.color);
    append_member(out, "caps", c.caps);
    if (c.specular >= 0) append_member(out, "specular", c.specular);
    out += '}';
}

// The figure's settings, each only where it differs from the default.
void append_figure(std::string &out, const SceneSettings &scene) {
    if (scene.occlusion.samples > 0) {
        out += "  \"ambient_occlusion\": {\"samples\": " + std::to_string(scene.occlusion.samples);
        if (scene.occlusion.distance > 0) append_member(out, "distance", scene.occlusion.distance);
        out += "},\n";
    }
    const MaterialDesc material;
    if (scene.material.specular != material.specular || scene.material.shininess != material.shininess) {
        out += "  \"material\": {";
        append_member(out, "specular", scene.material.specular, true);
        out += ", \"shininess\": " + std::to_string(scene.material.shininess) + "},\n";
    }
    const FogDesc &fog = scene.fog;
    if (!fog.enabled) return;
    out += "  \"fog\": {";
    bool first = true;
    if (!fog.automatic) {
        append_member(out, "start", fog.start, true);
        append_member(out, "end", fog.end);
        first = false;
    }
    if (fog.has_color) append_member(out, "color", fog.color, first);
    out += "},\n";
}

}  // namespace

std::string scene_json(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders) {
    std::string out = "{\n  \"version\": 1,\n";
    if (scene.has_camera) append_camera(out, scene.camera);
    const ImageDesc &image = scene.image;
    out += "  \"image\": {\"width\": " + std::to_string(image.width) + ", \"height\": " +
           std::to_string(image.height) + ", \"spp\": " + std::to_string(image.spp) + "},\n";
    out += "  \"background\": ";
    if (scene.transparent) out += "\"transparent\"";
    else append_vec3(out, scene.background);
    out += ",\n  \"ambient\": ";
    append_number(out, scene.ambient);
    out += scene.shadows ? ",\n  \"shadows\": true,\n" : ",\n  \"shadows\": false,\n";
    append_figure(out, scene);
    append_lights(out, scene.lights);
    out += "  \"cylinders\": [";
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        out += i == 0 ? "\n    " : ",\n    ";
        append_cylinder(out, cylinders[i]);
    }
    out += cylinders.empty() ? "]\n}\n" : "\n  ]\n}\n";
    return out;
}

void check_scene_output_path(const std::filesystem::path &path) {
    if (path.extension() != ".json") {
        throw InputError(path.string() + ": a scene file is written as .json, got '" + path.extension().string() + "'");
    }
    TemporaryFile probe{OutputTarget(path)};  // as check_output_path does for images
}

void write_scene_file(const std::filesystem::path &path, const SceneSettings &scene,
                      const LargeVector<CylinderDesc> &cylinders, const std::atomic<bool> *cancel) {
    write_file_replacing(path, scene_json(scene, cylinders), cancel);
}

}  // namespace cylcast
