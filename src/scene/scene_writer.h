// Writing scene files: what `cylcast convert` hands the user to edit. Every float is
// written so that the loader reads back the very same float, so rendering the file
// gives the bytes that rendering the input gave.
#pragma once

#include <atomic>
#include <filesystem>
#include <string>

#include "scene/scene.h"

namespace cylcast {

// The scene as JSON, version 1 (docs/scene-format.md): one cylinder a line. A scene
// without a camera is written without one, and is framed again when read.
std::string scene_json(const SceneSettings &scene, const LargeVector<CylinderDesc> &cylinders);
inline std::string scene_json(const Scene &scene) { return scene_json(scene, scene.cylinders); }

// Whether `path` names an HDF5 cylinder table (.h5, .hdf5) rather than a scene file.
bool table_path(const std::filesystem::path &path);
// InputError unless `path` ends in .json, .h5 or .hdf5 and a file can be made there.
void check_scene_output_path(const std::filesystem::path &path);
// scene_json written in place of `path`, as images are (util/output_file.h); for a
// table path, the cylinders alone as an HDF5 table (scene/hdf5_table.h).
void write_scene_file(const std::filesystem::path &path, const SceneSettings &scene,
                      const LargeVector<CylinderDesc> &cylinders, const std::atomic<bool> *cancel);

}  // namespace cylcast
