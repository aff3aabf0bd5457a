// Reading scene files (JSON, version 1; the format is in docs/scene-format.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "scene/scene.h"

namespace cylcast {

// Parses and validates a whole scene. `source` names the input in error messages.
// Throws InputError("<source>: <field path> <what is wrong>, got <value>").
Scene parse_scene(std::string_view json_text, const std::string &source);

// Reads the file, then parse_scene with the file's path as the source.
Scene load_scene(const std::filesystem::path &path);

// The command line's --width/--height/--spp, validated like the file's fields.
struct ImageOverrides {
    std::optional<int> width;
    std::optional<int> height;
    std::optional<int> spp;
};
void apply_overrides(Scene &scene, const ImageOverrides &overrides);

}  // namespace cylcast
