#include "scene/scene_writer.h"

#include <charconv>
#include <cstring>
#include <type_traits>

#include "scene/hdf5_table.h"
#include "scene/scene_keys.h"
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

using scene_keys::key;
namespace keys = scene_keys;

// `"key": `, the key spelt as the table spells it.
void append_key(std::string &out, std::string_view name) {
    out += '"';
    out += name;
    out += "\": ";
}

// A value that is one of the table's strings. Appended, not "\"" + ...: gcc 12 warns of
// an overlap there that is none.
std::string quoted(std::string_view text) {
    std::string result = "\"";
    result += text;
    return result += '"';
}

// A member of the top level, on a line of its own.
void append_top_key(std::string &out, std::string_view name) {
    out += "  ";
    append_key(out, name);
}

// `"key": value`, after a comma unless it is the object's first member.
template <class Value>
void append_member(std::string &out, std::string_view name, const Value &value, bool first = false) {
    if (!first) out += ", ";
    append_key(out, name);
    if constexpr (std::is_same_v<Value, glm::vec3>) append_vec3(out, value);
    else if constexpr (std::is_same_v<Value, bool>) out += value ? "true" : "false";
    else if constexpr (std::is_same_v<Value, float>) append_number(out, value);
    else if constexpr (std::is_integral_v<Value>) out += std::to_string(value);
    else out += value;
}

void append_camera(std::string &out, const CameraDesc &c) {
    append_top_key(out, key(keys::kScene, "camera"));
    out += '{';
    append_member(out, key(keys::kCamera, "eye"), c.eye, true);
    append_member(out, key(keys::kCamera, "target"), c.target);
    append_member(out, key(keys::kCamera, "up"), c.up);
    if (c.projection == Projection::orthographic) {
        append_member(out, key(keys::kCamera, "projection"), quoted(keys::kProjections[std::size_t(c.projection)]));
        append_member(out, key(keys::kCamera, "height"), c.height);
    } else {
        append_member(out, key(keys::kCamera, "fov"), c.fov_degrees);
    }
    out += "},\n";
}

void append_image(std::string &out, const ImageDesc &image) {
    append_top_key(out, key(keys::kScene, "image"));
    out += '{';
    append_member(out, key(keys::kImage, "width"), image.width, true);
    append_member(out, key(keys::kImage, "height"), image.height);
    append_member(out, key(keys::kImage, "spp"), image.spp);
    out += "},\n";
}

void append_lights(std::string &out, const std::vector<LightDesc> &lights) {
    append_top_key(out, key(keys::kScene, "lights"));
    out += '[';
    for (std::size_t i = 0; i < lights.size(); ++i) {
        out += i == 0 ? "\n    {" : ",\n    {";
        const LightDesc &l = lights[i];
        if (l.positional) {
            append_member(out, key(keys::kLight, "position"), l.position, true);
            if (l.falloff != Falloff::none)
                append_member(out, key(keys::kLight, "falloff"), quoted(keys::kFalloffs[std::size_t(l.falloff)]));
        } else {
            append_member(out, key(keys::kLight, "direction"), l.direction, true);
        }
        append_member(out, key(keys::kLight, "color"), l.color);
        if (l.space != LightSpace::world)
            append_member(out, key(keys::kLight, "space"), quoted(keys::kLightSpaces[std::size_t(l.space)]));
        out += '}';
    }
    out += lights.empty() ? "],\n" : "\n  ],\n";
}

void append_cylinder(std::string &out, const CylinderDesc &c) {
    out += '{';
    append_member(out, key(keys::kCylinder, "base"), c.base, true);
    append_member(out, key(keys::kCylinder, "top"), c.top);
    if (c.radius_at_top() == c.radius) {
        append_member(out, key(keys::kCylinder, "radius"), c.radius);
    } else {
        out += ", ";
        append_key(out, key(keys::kCylinder, "radii"));
        out += '[';
        append_number(out, c.radius);
        out += ", ";
        append_number(out, c.radius_at_top());
        out += ']';
    }
    append_member(out, key(keys::kCylinder, "color"), c.color);
    if (c.ends == kCapped || c.ends == kOpen) {
        append_member(out, key(keys::kCylinder, "caps"), c.ends == kCapped);
    } else {
        out += ", ";
        append_key(out, key(keys::kCylinder, "caps"));
        out += '[' + quoted(keys::kEnds[std::size_t(c.ends.base)]) + ", " + quoted(keys::kEnds[std::size_t(c.ends.top)]) + ']';
    }
    if (c.specular >= 0) append_member(out, key(keys::kCylinder, "specular"), c.specular);
    if (c.object != kOwnObject) append_member(out, key(keys::kCylinder, "object"), int(c.object));
    out += '}';
}

// The figure's settings, each only where it differs from the default.
void append_figure(std::string &out, const SceneSettings &scene) {
    if (scene.occlusion.samples > 0) {
        append_top_key(out, key(keys::kScene, "ambient_occlusion"));
        out += '{';
        append_member(out, key(keys::kOcclusion, "samples"), scene.occlusion.samples, true);
        if (scene.occlusion.distance > 0) append_member(out, key(keys::kOcclusion, "distance"), scene.occlusion.distance);
        out += "},\n";
    }
    const MaterialDesc material;
    if (scene.material.specular != material.specular || scene.material.shininess != material.shininess) {
        append_top_key(out, key(keys::kScene, "material"));
        out += '{';
        append_member(out, key(keys::kMaterial, "specular"), scene.material.specular, true);
        append_member(out, key(keys::kMaterial, "shininess"), scene.material.shininess);
        out += "},\n";
    }
    const FogDesc &fog = scene.fog;
    if (!fog.enabled) return;
    append_top_key(out, key(keys::kScene, "fog"));
    out += '{';
    bool first = true;
    if (!fog.automatic) {
        append_member(out, key(keys::kFog, "start"), fog.start, true);
        append_member(out, key(keys::kFog, "end"), fog.end);
        first = false;
    }
    if (fog.has_color) append_member(out, key(keys::kFog, "color"), fog.color, first);
    out += "},\n";
}

}  // namespace

std::string scene_json(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders) {
    std::string out = "{\n";
    append_top_key(out, key(keys::kScene, "version"));
    out += "1,\n";
    if (scene.has_camera) append_camera(out, scene.camera);
    append_image(out, scene.image);
    append_top_key(out, key(keys::kScene, "background"));
    if (scene.transparent) out += quoted(keys::kTransparent);
    else append_vec3(out, scene.background);
    out += ",\n";
    append_top_key(out, key(keys::kScene, "ambient"));
    append_number(out, scene.ambient);
    out += ",\n";
    append_top_key(out, key(keys::kScene, "shadows"));
    out += scene.shadows ? "true,\n" : "false,\n";
    append_figure(out, scene);
    append_lights(out, scene.lights);
    append_top_key(out, key(keys::kScene, "cylinders"));
    out += '[';
    for (std::size_t i = 0; i < cylinders.size(); ++i) {
        out += i == 0 ? "\n    " : ",\n    ";
        append_cylinder(out, cylinders[i]);
    }
    out += cylinders.empty() ? "]\n}\n" : "\n  ]\n}\n";
    return out;
}

bool table_path(const std::filesystem::path &path) {
    return path.extension() == ".h5" || path.extension() == ".hdf5";
}

void check_scene_output_path(const std::filesystem::path &path) {
    if (path.extension() != ".json" && !table_path(path)) {
        throw InputError(path.string() + ": a scene file is written as .json, or its cylinders as a table in .h5 or "
                         ".hdf5, got '" + path.extension().string() + "'");
    }
    TemporaryFile probe{OutputTarget(path)};  // as check_output_path does for images
}

void write_scene_file(const std::filesystem::path &path, const SceneSettings &scene,
                      const LargeVector<CylinderDesc> &cylinders, const std::atomic<bool> *cancel) {
    if (table_path(path)) return hdf5::write_table(path, cylinders, cancel);
    write_file_replacing(path, scene_json(scene, cylinders), cancel);
}

}  // namespace cylcast
