#include "import/import.h"

#include "import/csv.h"
#include "import/formats.h"
#include "import/hdf5.h"
#include "import/swc.h"
#include "import/tck.h"
#include "import/trk.h"
#include "util/error.h"

namespace cylcast {
namespace {

Scene load_whole_geometry(InputFormat format, const std::filesystem::path &path, const InputOptions &options) {
    switch (format) {
    case InputFormat::swc: return load_swc(path, options.warnings);
    case InputFormat::csv: return load_csv(path, options.warnings);
    case InputFormat::tck:
        return streamline_scene(load_tck(path), options.streamlines, path.string(), options.warnings);
    case InputFormat::trk:
        return streamline_scene(load_trk(path, options.warnings), options.streamlines, path.string(), options.warnings);
    default: break;
    }
    MoleculeStats stats;
    Scene scene = load_molecule(path, options.molecule, &stats);
    if (options.warnings)
        options.warnings->insert(options.warnings->end(), stats.warnings.begin(), stats.warnings.end());
    return scene;
}

// A format that cannot be read in part is read whole and cut to the share.
Scene load_geometry(InputFormat format, const std::filesystem::path &path, const InputOptions &options) {
    if (format == InputFormat::hdf5) return load_hdf5(path, options.share);
    if (format == InputFormat::tck && !options.share.whole())
        return streamline_share(tck_scan(path), options.streamlines, options.share, path.string());
    if (format == InputFormat::trk && !options.share.whole())
        return streamline_share(trk_scan(path), options.streamlines, options.share, path.string());
    Scene scene = load_whole_geometry(format, path, options);
    keep_share(scene, options.share);
    return scene;
}

void check_share(const std::filesystem::path &path, Share share) {
    if (share.count == 0 || share.index >= share.count)
        throw InputError(path.string() + ": share " + std::to_string(share.index) + " of " +
                         std::to_string(share.count) + " does not exist (a share's index is below its count, "
                         "which is at least 1)");
}

}  // namespace

InputFormat input_format(const std::filesystem::path &path) {
    if (const std::optional<NamedFormat> named = format_of(path)) return named->format;
    throw InputError(path.string() + ": unknown kind of file '" + lower_extension(path) + "' (known: " +
                     known_extensions() + ")");
}

Scene import_defaults() {
    Scene scene;
    scene.has_camera = false;
    scene.image = {1280, 960, 4};
    scene.background = {1, 1, 1};
    // Ambient occlusion on, as in VMD's figures: a strong ambient term that the
    // occlusion shades, under a key light over the viewer's left shoulder that turns
    // with the view.
    scene.ambient = 0.5f;
    scene.occlusion = {kImportOcclusionSamples, 0};
    LightDesc key;
    key.direction = {1, -1, -1};
    key.color = {0.6f, 0.6f, 0.6f};
    key.space = LightSpace::camera;
    scene.lights = {key};
    scene.shadows = true;
    return scene;
}

std::optional<InputFormat> standard_input_format(const std::filesystem::path &path, const std::string &name) {
    if (name.empty()) return std::nullopt;
    if (path != "-") {
        throw InputError("--format is for standard input (-): " + path.string() + " is read as its extension says");
    }
    if (name == "json") return InputFormat::scene;
    if (name == "csv") return InputFormat::csv;
    if (name == "swc") return InputFormat::swc;
    throw InputError("--format must be json, csv or swc, the formats standard input is read in (a molecule or an "
                     "HDF5 table is read from its file), got " + name);
}

Scene load_input(const std::filesystem::path &path, const InputOptions &options) {
    const InputFormat format = options.format ? *options.format : input_format(path);
    check_share(path, options.share);
    if (format == InputFormat::scene) {
        if (!options.scene_defaults.empty()) {
            throw InputError("--scene-defaults is for imported files; " + path.string() +
                             " is a scene file, which states its own settings");
        }
        if (!options.share.whole()) return load_scene_share(path, options.share, options.parse);
        return load_scene(path, options.parse);
    }
    Scene scene = import_defaults();
    if (!options.scene_defaults.empty()) apply_defaults_file(scene, options.scene_defaults);
    Scene geometry = load_geometry(format, path, options);
    scene.cylinders = std::move(geometry.cylinders);
    scene.indices = std::move(geometry.indices);
    return scene;
}

}  // namespace cylcast
