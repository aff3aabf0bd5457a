#include "api/cylinder_arrays.h"

#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>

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
        if (!std::isfinite(x)) fail(index(row, column), "must be a finite number, got " + shown(x));
        if (!(std::abs(x) <= FLT_MAX)) fail(index(row, column), "must be within float range, got " + shown(x));
        return static_cast<float>(x);
    }

    float coordinate(std::size_t row, std::size_t column) const {
        static_assert(kMaxCoordinate == 1e9, "the message below states the limit");
        const float x = number(row, column);
        if (std::abs(x) > kMaxCoordinate) fail(index(row, column), "must be between -1e9 and 1e9, got " + shown(x));
        return x;
    }

    float radius(std::size_t row) const {
        const float x = coordinate(row, 0);
        // After rounding, as in the file: 1e-50 is positive but becomes a float zero.
        if (!(x > 0)) fail(index(row, 0), "must be > 0, got " + shown(at(row, 0)));
        return x;
    }

    float color_component(std::size_t row, std::size_t column) const {
        static_assert(kMaxColor == 1e6, "the message below states the limit");
        const float x = number(row, column);
        if (x < 0) fail(index(row, column), "must be >= 0, got " + shown(x));
        if (x > kMaxColor) fail(index(row, column), "must be <= 1e6, got " + shown(x));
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
        if (!arrays.caps.empty()) c.caps = caps.flag(i);
        if (c.top == c.base)
            top.fail(Column::row_index(i), "must differ from base" + Column::row_index(i) + ", got " + point_text(c.top));
    }
    return cylinders;
}

}  // namespace cylcast::api
