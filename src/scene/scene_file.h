// Reading scene files (JSON, version 1; the format is in docs/scene-format.md).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "scene/scene.h"

namespace cylcast {

// How a large cylinders array is read: cut at its records into chunks of about
// `chunk_bytes`, parsed on `threads` threads (0: one a core). A smaller array is read
// with the rest of the file. What is accepted, and every message, never depend on these.
// 256 KiB chunks keep each parser's index in the caches: 10^6 cylinders (186 MB) loaded
// in 210 ms on 2 threads, against 465 ms in chunks of 4 MiB and 750 ms in one piece.
struct LoadReport {
    std::size_t text_bytes = 0;  // of the file
    bool chunked = false;        // its cylinders read in chunks, not the whole file at once
};
struct ParseOptions {
    unsigned threads = 0;
    std::size_t chunk_bytes = std::size_t(256) << 10;
    LoadReport *report = nullptr;  // where set, told how the file was read (for the memory estimate)
};

// Parses and validates a whole scene. `source` names the input in error messages.
// Throws InputError("<source>: <field path> <what is wrong>, got <value>").
Scene parse_scene(std::string_view json_text, const std::string &source, const ParseOptions &options = {});

// Reads the file, then parse_scene with the file's path as the source.
Scene load_scene(const std::filesystem::path &path, const ParseOptions &options = {});

// Share `share` of the file's cylinders, each with its index (Scene::indices), and
// its settings, with no more of its text in memory than a window of 4 MiB, a chunk
// and the settings: the file is streamed twice (a regular file only), first to count
// the records of its cylinders array and keep the text around it, then to keep the
// share's records, which alone are parsed. The settings and the kept records are
// checked, with the whole-file parse's messages ("<path>: cylinders[7].radius must be
// > 0, got -1"); the records of other shares only for the structure that delimits them.
Scene load_scene_share(const std::filesystem::path &path, Share share, const ParseOptions &options = {});

// Keeps share `share` of the scene's cylinders, with their indices (none if whole).
void keep_share(Scene &scene, Share share);

// A scene file without cylinders, as a scene built in code states its settings
// (include/cylcast/cylcast.h): every key read and checked as parse_scene does.
Scene parse_settings(std::string_view json_text, const std::string &source);

// --scene-defaults: a scene file without cylinders, each of whose top-level keys
// replaces that key of `scene` whole (a camera also ends the framing).
void apply_defaults_file(Scene &scene, const std::filesystem::path &path);

// The command line's --width/--height/--spp, validated like the file's fields.
struct ImageOverrides {
    std::optional<int> width;
    std::optional<int> height;
    std::optional<int> spp;
};
void apply_overrides(Scene &scene, const ImageOverrides &overrides);

}  // namespace cylcast
