#include "import/import.h"

#include "import/csv.h"
#include "import/formats.h"
#include "import/swc.h"
#include "util/error.h"

namespace cylcast {
namespace {

Scene load_geometry(InputFormat format, const std::filesystem::path &path, const InputOptions &options) {
    switch (format) {
    case InputFormat::swc: return load_swc(path);
    case InputFormat::csv: return load_csv(path);
    default: return load_molecule(path, options.molecule);
    }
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

Scene load_input(const std::filesystem::path &path, const InputOptions &options) {
    const InputFormat format = input_format(path);
    if (format == InputFormat::scene) {
        if (!options.scene_defaults.empty()) {
            throw InputError("--scene-defaults is for imported files; " + path.string() +
                             " is a scene file, which states its own settings");
        }
        return load_scene(path, options.parse);
    }
    Scene scene = import_defaults();
    if (!options.scene_defaults.empty()) apply_defaults_file(scene, options.scene_defaults);
    scene.cylinders = load_geometry(format, path, options).cylinders;
    return scene;
}

}  // namespace cylcast
