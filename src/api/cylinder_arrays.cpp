#include "api/cylinder_arrays.h"

#include <charconv>
#include <cmath>
#include <cstring>

#include "scene/cylinder_rules.h"
#include "util/error.h"

namespace cylcast::api {
namespace {

// The shortest text that reads back as the value, as the user's numpy would print it.
std::string shown(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    char text[32];
    const auto end = std::to_chars(text, text + sizeof text, value).ptr;
    return std::string(text, end);
}

// One array and where its messages go.
class Column {
public:
    Column(const ArrayView &view, const char *name, const std::string &source)
        : view_(view), name_(name), source_(source) {}

    [[noreturn]] void fail(const std::string &where, const std::string &problem) const {
        throw InputError(source_ + ": " + name_ + where + " " + problem);
    }

    void require_shape(std::size_t rows, std::size_t columns, Element kind = Element::float64) const {
        if (view_.data == nullptr) fail("", "is missing");
        if (kind == Element::boolean && view_.element != Element::boolean) fail("", "must be an array of booleans");
        if (kind != Element::boolean && view_.element == Element::boolean) fail("", "must be an array of numbers");
        if (view_.columns != columns)
            fail("", "must have " + std::to_string(columns) + " column" + (columns == 1 ? "" : "s") + ", got " +
                         std::to_string(view_.columns));
        if (view_.rows != rows)
            fail("", "must have a row for each of the " + std::to_string(rows) + " cylinders, got " +
                         std::to_string(view_.rows));
    }

    double at(std::size_t row, std::size_t column) const {
        const char *p = static_cast<const char *>(view_.data) + std::ptrdiff_t(row) * view_.row_stride +
                        std::ptrdiff_t(column) * view_.column_stride;
        switch (view_.element) {
        case Element::float32: return load<float>(p);
        case Element::float64: return load<double>(p);
        case Element::boolean: return load<bool>(p) ? 1 : 0;
        }
        return 0;
    }

    bool flag(std::size_t row) const { return at(row, 0) != 0; }

    // The scene file's number(): finite and within float range, rounded once.
    float number(std::size_t row, std::size_t column) const {
        const double x = at(row, column);
        obey(rules::finite(x), row, column, x);
        obey(rules::float_range(x), row, column, x);
        return static_cast<float>(x);
    }

    float coordinate(std::size_t row, std::size_t column) const {
        const float x = number(row, column);
        obey(rules::coordinate(x), row, column, x);
        return x;
    }

    // Shows the value as given, not its rounding: 1e-50 is positive but rounds to zero.
    float radius(std::size_t row) const {
        const float x = coordinate(row, 0);
        obey(rules::positive(x), row, 0, at(row, 0));
        return x;
    }

    float color_component(std::size_t row, std::size_t column) const {
        const float x = number(row, column);
        obey(rules::color_component(x), row, column, x);
        return x;
    }

    glm::vec3 point(std::size_t row) const {
        return {coordinate(row, 0), coordinate(row, 1), coordinate(row, 2)};
    }
    glm::vec3 color(std::size_t row) const {
        return {color_component(row, 0), color_component(row, 1), color_component(row, 2)};
    }

    static std::string row_index(std::size_t row) {
        std::string text = "[";  // as in point_text
        text += std::to_string(row);
        return text += "]";
    }
    std::string index(std::size_t row, std::size_t column) const {
        return view_.columns == 1 ? row_index(row) : row_index(row) + "[" + std::to_string(column) + "]";
    }

private:
    void obey(const char *problem, std::size_t row, std::size_t column, double shown_value) const {
        if (problem != nullptr) fail(index(row, column), problem + (", got " + shown(shown_value)));
    }

    // Strided arrays need not be aligned for their element.
    template <class T>
    static T load(const char *p) {
        T value;
        std::memcpy(&value, p, sizeof value);
        return value;
    }

    const ArrayView &view_;
    std::string name_;
    const std::string &source_;
};

std::string point_text(glm::vec3 p) {
    std::string text = "[";  // appended, not "[" + ...: gcc 12 warns of an overlap there that is none
    text += shown(p.x) + ", " + shown(p.y) + ", " + shown(p.z);
    return text += "]";
}

}  // namespace

LargeVector<CylinderDesc> read_cylinders(const CylinderArrays &arrays, const std::string &source) {
    const Column base(arrays.base, "base", source), top(arrays.top, "top", source);
    const Column radius(arrays.radius, "radius", source), color(arrays.color, "color", source);
    const Column caps(arrays.caps, "caps", source);
    const std::size_t n = arrays.base.rows;
    if (n > kMaxCylinders)
        base.fail("", "must have at most " + std::to_string(kMaxCylinders) + " rows, got " + std::to_string(n));
    base.require_shape(n, 3);
    top.require_shape(n, 3);
    radius.require_shape(n, 1);
    if (!arrays.color.empty()) color.require_shape(n, 3);
    if (!arrays.caps.empty()) caps.require_shape(n, 1, Element::boolean);

    LargeVector<CylinderDesc> cylinders(n);
    for (std::size_t i = 0; i < n; ++i) {
        CylinderDesc &c = cylinders[i];
        c.base = base.point(i);
        c.top = top.point(i);
        c.radius = radius.radius(i);
        if (!arrays.color.empty()) c.color = color.color(i);
        if (!arrays.caps.empty()) c.ends = caps.flag(i) ? kCapped : kOpen;
        if (const char *problem = rules::distinct_ends(c.base, c.top))
            top.fail(Column::row_index(i), problem + Column::row_index(i) + ", got " + point_text(c.top));
    }
    return cylinders;
}

}  // namespace cylcast::api
