#include <cstdio>
#include <utility>

#include "api/cylinder_arrays.h"
#include "api/guard.h"
#include "session/scene_data.h"
#include "import/import.h"
#include "scene/scene_file.h"
#include "scene/warnings.h"

namespace cylcast::api {
namespace {

cylcast::MoleculeStyle internal_style(MoleculeStyle style) {
    switch (style) {
    case api::MoleculeStyle::sticks: return cylcast::MoleculeStyle::sticks;
    case api::MoleculeStyle::ball_and_stick: return cylcast::MoleculeStyle::ball_and_stick;
    default: return cylcast::MoleculeStyle::licorice;
    }
}

std::string shown(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", x);
    return text;
}

// Checked here, for every client: the command line's flags name the same fields.
cylcast::StreamlineOptions internal_streamlines(const StreamlineOptions &o) {
    if (!(o.radius >= 0 && o.radius <= kMaxCoordinate))
        throw cylcast::InputError("streamlines.radius must be >= 0 (0: automatic) and at most 1e9, got " + shown(o.radius));
    if (o.every < 1) throw cylcast::InputError("streamlines.every must be >= 1, got 0");
    cylcast::StreamlineOptions in{o.radius, o.every, o.max_streamlines, std::nullopt};
    if (!o.color) return in;
    for (int c = 0; c < 3; ++c)
        if (!((*o.color)[c] >= 0 && (*o.color)[c] <= 1))
            throw cylcast::InputError("streamlines.color[" + std::to_string(c) + "] must be in [0, 1], got " +
                             shown((*o.color)[c]));
    in.color = glm::vec3((*o.color)[0], (*o.color)[1], (*o.color)[2]);
    return in;
}

}  // namespace

ArrayView::ArrayView(std::span<const float> values, std::size_t columns)
    : data(values.data()), element(Element::float32), rows(values.size() / columns), columns(columns),
      row_stride(std::ptrdiff_t(columns * sizeof(float))), column_stride(sizeof(float)) {}

ArrayView::ArrayView(std::span<const double> values, std::size_t columns)
    : data(values.data()), element(Element::float64), rows(values.size() / columns), columns(columns),
      row_stride(std::ptrdiff_t(columns * sizeof(double))), column_stride(sizeof(double)) {}

ArrayView::ArrayView(std::span<const bool> values)
    : data(values.data()), element(Element::boolean), rows(values.size()), row_stride(sizeof(bool)) {}

ArrayView::ArrayView(std::span<const std::int64_t> values)
    : data(values.data()), element(Element::int64), rows(values.size()), row_stride(sizeof(std::int64_t)) {}

Scene Scene::from_arrays(const CylinderArrays &cylinders, std::string_view settings, const std::string &source) {
    return from_arrays(cylinders, TubeArrays{}, settings, source);
}

Scene Scene::from_arrays(const CylinderArrays &cylinders, const TubeArrays &tubes, std::string_view settings,
                         const std::string &source) {
    return guarded([&] {
        auto data = std::make_shared<Data>();
        data->source = source;
        data->scene = parse_settings(settings, source);
        data->scene.cylinders = read_cylinders(cylinders, source);
        if (!tubes.points.empty() || !tubes.offsets.empty()) append_tubes(tubes, source, data->scene.cylinders);
        return Scene(std::move(data));
    });
}

Scene Scene::load(const std::filesystem::path &path, const LoadOptions &options) {
    return guarded([&] {
        auto data = std::make_shared<Data>();
        data->source = path.string();
        InputOptions in;
        in.molecule = {options.molecule.bond_radius, options.molecule.model, options.molecule.hydrogens,
                       options.molecule.waters, std::nullopt, options.molecule.cells};
        if (options.molecule.style) in.molecule.style = internal_style(*options.molecule.style);
        in.streamlines = internal_streamlines(options.streamlines);
        in.warnings = &data->warnings;
        in.scene_defaults = options.scene_defaults;
        in.parse = {.threads = options.threads, .report = &data->report};
        in.share = {options.share.index, options.share.count};
        in.format = standard_input_format(path, options.format);
        data->scene = load_input(path, in);
        apply_overrides(data->scene, {options.width, options.height, options.spp});
        if (options.transparent) data->scene.transparent = true;
        return Scene(std::move(data));
    });
}

std::size_t Scene::cylinder_count() const {
    return data_->scene.cylinders.size();
}

unsigned Scene::width() const {
    return unsigned(data_->scene.image.width);
}

unsigned Scene::height() const {
    return unsigned(data_->scene.image.height);
}

unsigned Scene::samples() const {
    return unsigned(data_->scene.image.spp);
}

bool Scene::transparent() const {
    return data_->scene.transparent;
}

const std::string &Scene::source() const {
    return data_->source;
}

std::vector<std::string> Scene::warnings() const {
    return data_->warnings_with(likely_mistakes(data_->scene, data_->source));
}

}  // namespace cylcast::api
