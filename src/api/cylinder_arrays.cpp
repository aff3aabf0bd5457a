#include "api/cylinder_arrays.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "scene/cylinder_rules.h"
#include "scene/tubes.h"
#include "util/error.h"

namespace cylcast::api {
namespace {

static_assert(int(End::flat) == int(cylcast::End::flat) && int(End::round) == int(cylcast::End::round) &&
                  int(End::none) == int(cylcast::End::open),
              "an array's End numbers are the scene's");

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

    void require_columns(std::size_t columns, Element kind = Element::float64) const {
        if (view_.data == nullptr) fail("", "is missing");
        if (kind == Element::boolean && view_.element != Element::boolean) fail("", "must be an array of booleans");
        if (kind != Element::boolean && view_.element == Element::boolean) fail("", "must be an array of numbers");
        if (view_.columns != columns)
            fail("", "must have " + std::to_string(columns) + " column" + (columns == 1 ? "" : "s") + ", got " +
                         std::to_string(view_.columns));
    }

    // `rows` rows, one for each of the `what` (cylinders, points...).
    void require_shape(std::size_t rows, std::size_t columns, Element kind = Element::float64,
                       const char *what = "cylinders") const {
        require_columns(columns, kind);
        if (view_.rows != rows)
            fail("", "must have a row for each of the " + std::to_string(rows) + " " + what + ", got " +
                         std::to_string(view_.rows));
    }

    std::size_t rows() const { return view_.rows; }

    double at(std::size_t row, std::size_t column) const {
        const char *p = static_cast<const char *>(view_.data) + std::ptrdiff_t(row) * view_.row_stride +
                        std::ptrdiff_t(column) * view_.column_stride;
        switch (view_.element) {
        case Element::float32: return load<float>(p);
        case Element::float64: return load<double>(p);
        case Element::boolean: return load<bool>(p) ? 1 : 0;
        case Element::int64: return double(load<std::int64_t>(p));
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

    // A cone's radius, which may be 0 at one end.
    float cone_radius(std::size_t row) const {
        const float x = coordinate(row, 0);
        obey(rules::non_negative(x), row, 0, x);
        return x;
    }

    // An End's number.
    cylcast::End end(std::size_t row, std::size_t column) const {
        const double x = at(row, column);
        if (x != 0 && x != 1 && x != 2) obey("must be 0 (flat), 1 (round) or 2 (none)", row, column, x);
        return cylcast::End(int(x));  // End's order, api::End's, is cylcast::End's
    }

    // A whole number in [lo, hi], as an offset into another array.
    std::size_t offset(std::size_t row, std::size_t lo, std::size_t hi, const std::string &range) const {
        const double x = at(row, 0);
        if (!(x >= double(lo) && x <= double(hi)) || x != std::floor(x)) obey(range.c_str(), row, 0, x);
        return std::size_t(x);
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

// A cone's radii, read once its ends are known (a sphere needs equal ones).
void read_cone(const Column &radius, const Column &top_radius, std::size_t i, CylinderDesc &c) {
    c.radius = radius.cone_radius(i);
    const float top = top_radius.cone_radius(i);
    if (const char *problem = rules::radii(c.radius, top, c.sphere() && c.ends.round()))
        top_radius.fail(Column::row_index(i), problem + (", got " + shown(top)));
    c.top_radius = top == c.radius ? -1 : top;  // as the scene file's "radii" reads
}

}  // namespace

LargeVector<CylinderDesc> read_cylinders(const CylinderArrays &arrays, const std::string &source) {
    const Column base(arrays.base, "base", source), top(arrays.top, "top", source);
    const Column radius(arrays.radius, "radius", source), color(arrays.color, "color", source);
    const Column caps(arrays.caps, "caps", source), top_radius(arrays.top_radius, "top_radius", source);
    const Column ends(arrays.ends, "ends", source);
    if (arrays.base.empty() && arrays.top.empty() && arrays.radius.empty()) return {};  // a scene of tubes only
    const std::size_t n = arrays.base.rows;
    if (n > kMaxCylinders)
        base.fail("", "must have at most " + std::to_string(kMaxCylinders) + " rows, got " + std::to_string(n));
    base.require_shape(n, 3);
    top.require_shape(n, 3);
    radius.require_shape(n, 1);
    if (!arrays.color.empty()) color.require_shape(n, 3);
    if (!arrays.caps.empty()) caps.require_shape(n, 1, Element::boolean);
    if (!arrays.top_radius.empty()) top_radius.require_shape(n, 1);
    if (!arrays.ends.empty()) ends.require_shape(n, 2);
    if (!arrays.ends.empty() && !arrays.caps.empty()) ends.fail("", "must not be given with caps");

    LargeVector<CylinderDesc> cylinders(n);
    for (std::size_t i = 0; i < n; ++i) {
        CylinderDesc &c = cylinders[i];
        c.base = base.point(i);
        c.top = top.point(i);
        if (!arrays.color.empty()) c.color = color.color(i);
        if (!arrays.caps.empty()) c.ends = caps.flag(i) ? kCapped : kOpen;
        if (!arrays.ends.empty()) c.ends = {ends.end(i, 0), ends.end(i, 1)};
        if (arrays.top_radius.empty()) c.radius = radius.radius(i);
        else read_cone(radius, top_radius, i, c);
        if (const char *problem = rules::distinct_ends(c.base, c.top, c.ends))
            top.fail(Column::row_index(i), problem + Column::row_index(i) + ", got " + point_text(c.top));
    }
    return cylinders;
}

void append_tubes(const TubeArrays &arrays, const std::string &source, LargeVector<CylinderDesc> &out) {
    const Column points(arrays.points, "tubes.points", source), offsets(arrays.offsets, "tubes.offsets", source);
    const Column radius(arrays.radius, "tubes.radius", source), color(arrays.color, "tubes.color", source);
    const std::size_t m = arrays.points.rows;
    points.require_columns(3);
    offsets.require_columns(1);
    if (offsets.rows() == 0) offsets.fail("", "must have T + 1 entries for T tubes, got none");
    const std::size_t tubes = offsets.rows() - 1;
    if (m > kMaxCylinders)
        points.fail("", "must have at most " + std::to_string(kMaxCylinders) + " rows, got " + std::to_string(m));
    radius.require_shape(m, 1, Element::float64, "points");
    if (!arrays.color.empty()) color.require_columns(3);
    if (!arrays.color.empty() && color.rows() != m && color.rows() != tubes)
        color.fail("", "must have a row for each of the " + std::to_string(m) + " points or each of the " +
                           std::to_string(tubes) + " tubes, got " + std::to_string(color.rows()));
    offsets.offset(0, 0, 0, "must be 0");
    offsets.offset(tubes, m, m, "must be " + std::to_string(m) + ", the number of points");
    const bool per_tube = !arrays.color.empty() && color.rows() == tubes && tubes != m;
    for (const End cap : {arrays.first_cap, arrays.last_cap})
        if (int(cap) < 0 || int(cap) > int(End::none))
            throw InputError(source + ": tubes' caps must be End::flat, End::round or End::none, got " +
                             std::to_string(int(cap)));
    const Ends caps{cylcast::End(arrays.first_cap), cylcast::End(arrays.last_cap)};
    const glm::vec3 grey = CylinderDesc().color;
    std::size_t first = 0;
    for (std::size_t t = 0; t < tubes; ++t) {
        const std::size_t end = offsets.offset(t + 1, first + 1, m, "must be > tubes.offsets[" + std::to_string(t) +
                                                                          "] (" + std::to_string(first) + ") and <= " +
                                                                          std::to_string(m));
        const auto point = [&](std::size_t k) { return points.point(first + k); };
        const auto radius_at = [&](std::size_t k) { return radius.radius(first + k); };
        const auto color_at = [&](std::size_t k) {
            return arrays.color.empty() ? grey : color.color(per_tube ? t : first + k);
        };
        if (out.size() + tube_pieces(end - first, point) > kMaxCylinders)
            points.fail("", "make more than " + std::to_string(kMaxCylinders) + " pieces with the cylinders");
        append_tube(end - first, point, radius_at, color_at, caps, -1, std::uint32_t(t), out);
        first = end;
    }
}

}  // namespace cylcast::api
