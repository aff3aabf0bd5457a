#include <utility>

#include "api/cylinder_arrays.h"
#include "api/scene_data.h"
#include "import/import.h"
#include "scene/scene_file.h"
#include "scene/warnings.h"

namespace cylcast::api {

ArrayView::ArrayView(std::span<const float> values, std::size_t columns)
    : data(values.data()), element(Element::float32), rows(values.size() / columns), columns(columns),
      row_stride(std::ptrdiff_t(columns * sizeof(float))), column_stride(sizeof(float)) {}

ArrayView::ArrayView(std::span<const double> values, std::size_t columns)
    : data(values.data()), element(Element::float64), rows(values.size() / columns), columns(columns),
      row_stride(std::ptrdiff_t(columns * sizeof(double))), column_stride(sizeof(double)) {}

ArrayView::ArrayView(std::span<const bool> values)
    : data(values.data()), element(Element::boolean), rows(values.size()), row_stride(sizeof(bool)) {}

Scene Scene::from_arrays(const CylinderArrays &cylinders, std::string_view settings, const std::string &source) {
    auto data = std::make_shared<Data>();
    data->source = source;
    data->scene = parse_settings(settings, source);
    data->scene.cylinders = read_cylinders(cylinders, source);
    return Scene(std::move(data));
}

Scene Scene::load(const std::filesystem::path &path) {
    auto data = std::make_shared<Data>();
    data->source = path.string();
    data->scene = load_input(path, InputOptions{});
    return Scene(std::move(data));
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

std::vector<std::string> Scene::warnings() const {
    return likely_mistakes(data_->scene, data_->source);
}

}  // namespace cylcast::api
