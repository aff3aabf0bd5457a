#include "scene/scene_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <memory>
#include <optional>
#include <simdjson.h>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "scene/cylinder_rules.h"
#include "scene/json_diagnosis.h"
#include "scene/materials.h"
#include "scene/scene_keys.h"
#include "scene/tubes.h"
#include "util/error.h"
#include "util/huge_pages.h"
#include "util/text.h"
#include "util/read_file.h"

// simdjson's On-Demand API reads the file in one pass and builds the Scene as it goes:
// a scene of 10^6 cylinders loads in a fraction of a second, with no document in
// memory. It is lazy, so every value is read, and so checked, here; a key is matched
// by its bytes. When it objects to the text, or a value breaks a rule, nlohmann-json
// reads the whole file again (json_diagnosis.h): a syntax error or a duplicate key
// anywhere is reported first, as before, and in nlohmann's words, which give the line
// and column where simdjson gives none.

namespace cylcast {
namespace {

namespace od = simdjson::ondemand;

// Where a value sits, as a chain through the readers' stack frames, spelled out only
// for a message: building a string for each of 10^7 values would cost more than
// parsing them.
struct Path {
    const Path *parent;
    std::string_view key;  // in an object
    std::size_t index;     // in an array
    bool in_array;
};

std::string spell(const Path *path) {
    if (path == nullptr) return "";
    const std::string head = spell(path->parent);
    return path->in_array ? head + "[" + std::to_string(path->index) + "]" : join_key(head, path->key);
}

std::string range_problem(int lo, int hi) {
    return lo == hi ? "must be " + std::to_string(lo)
                    : "must be in " + std::to_string(lo) + ".." + std::to_string(hi);
}

// Thrown by a Source that only reads part of a file (a chunk of the cylinders array,
// or the file without it): the whole file then goes through the one path that
// explains errors, so every message stays what it is.
struct ReadWhole {};

// The text being read and the name to blame, for the error path.
class Source {
public:
    // A `partial` source throws ReadWhole at the first doubt instead of explaining it.
    Source(std::string_view text, const std::string &name, bool partial = false)
        : text_(text), name_(name), partial_(partial) {}

    std::string_view from(const char *start) const { return text_.substr(start - text_.data()); }

    // A syntax error, NUL byte or duplicate key anywhere in the file outranks whatever
    // the caller found; checked once, when the first error is found.
    void check() const {
        if (partial_) throw ReadWhole{};
        if (checked_) return;
        check_json(text_, name_);
        checked_ = true;
    }

    [[noreturn]] void reject(const Path *path, const std::string &problem) const {
        check();
        const std::string where = spell(path);
        throw InputError(name_ + ": " + (where.empty() ? "top level" : where) + " " + problem);
    }

    // Shows the value at the front of `shown`, which check() has just found valid.
    [[noreturn]] void reject_showing(const Path *path, const std::string &problem, std::string_view shown) const {
        check();
        reject(path, problem + ", got " + show_json(shown));
    }

    // simdjson's objection. nlohmann has rejected all that simdjson does in every test
    // and fuzzing run, so this message, in simdjson's words, is only the fallback.
    [[noreturn]] void invalid(simdjson::error_code error, const char *where) const {
        check();
        std::string message = name_ + ": invalid JSON: " + simdjson::error_message(error);
        if (where != nullptr) message += " (" + position_of(text_, where - text_.data()) + ")";
        throw InputError(message);
    }

private:
    std::string_view text_;
    const std::string &name_;
    bool partial_;
    mutable bool checked_ = false;
};

using scene_keys::Keys;
using scene_keys::index;

// The known key a misspelt one most likely meant: the nearest by edit distance
// (transpositions counted as one edit, case ignored), within one edit for a key of up
// to 4 letters and two for a longer one; the first in the table on a tie.
std::optional<std::string_view> nearest_key(std::string_view key, std::span<const std::string_view> known) {
    const std::size_t most = key.size() <= 4 ? 1 : 2;
    std::optional<std::string_view> best;
    std::size_t best_distance = most + 1;
    for (std::string_view candidate : known) {
        const std::size_t d = edit_distance(key, candidate);
        if (d < best_distance) best = candidate, best_distance = d;
    }
    return best;
}

std::string list(std::span<const std::string_view> keys) {
    std::string text;
    for (std::string_view key : keys) text += (text.empty() ? "" : ", ") + std::string(key);
    return text;
}

// One value of the document with its path, so every check can name what it rejects.
// Each reads its value once, as On-Demand requires.
class Field {
public:
    Field(const Source &source, const Path *path, od::value value)
        : source_(&source), path_(path), value_(value), text_(source.from(value.raw_json_token().data())) {}

    [[noreturn]] void fail(const std::string &problem, const std::string &got) const {
        source_->reject(path_, problem + ", got " + got);
    }
    [[noreturn]] void fail(const std::string &problem) const { source_->reject_showing(path_, problem, text_); }

    // For a rule across keys, checked after the object: names `key`, shows nothing.
    [[noreturn]] void fail_member(std::string_view key, const std::string &problem) const {
        const Path path{path_, key, 0, false};
        source_->reject(&path, problem);
    }

    // For a rule across keys, checked after the object: names `key` and shows `shown`.
    [[noreturn]] void fail_member(std::string_view key, std::string_view shown, const std::string &problem) const {
        const Path path{path_, key, 0, false};
        source_->reject_showing(&path, problem, shown);
    }

    void require(unsigned seen, std::span<const std::string_view> known,
                 std::initializer_list<std::size_t> required) const {
        for (std::size_t key : required) {
            const Path path{path_, known[key], 0, false};
            if ((seen & (1u << key)) == 0) source_->reject(&path, "is missing");
        }
    }

    // Calls read(k, member) for each member, in file order, with k the index of its
    // key in `known`. Returns the keys seen, bit k for known[k].
    template <std::size_t N, class Read>
    unsigned members(const Keys<N> &known, Read &&read) {
        if (type() != od::json_type::object) fail("must be an object");
        od::object object = take(value_.get_object());
        unsigned seen = 0;
        for (auto result : object) {
            od::field member = take(std::move(result));
            const std::size_t key = key_index(member, known);
            const Path path{path_, known[key], 0, false};
            if ((seen & (1u << key)) != 0) source_->reject(&path, "appears twice");
            seen |= 1u << key;
            Field field(*source_, &path, member.value());
            read(key, field);
        }
        return seen;
    }

    // Counted before the elements are read, so an oversized array fails fast.
    // `shortest` is the size of the shortest valid element in bytes: the reservation
    // then never exceeds what the file could hold, whatever the count.
    template <class Vector, class Read>
    Vector array_of(std::size_t limit, std::size_t shortest, Read &&read) {
        Vector result;
        result.reserve(std::min(counted(limit), text_.size() / shortest));
        for_each([&](Field &field) { result.push_back(read(field)); });
        return result;
    }

    // read(element) for each element of an array of at most `limit`, whose results
    // go elsewhere.
    template <class Read>
    void each(std::size_t limit, Read &&read) {
        counted(limit);
        for_each(read);
    }

    // A literal beyond a double's range (1e400) is read as infinite, so out of float range.
    float number() {
        if (type() != od::json_type::number) fail("must be a number");
        double x = 0;
        if (value_.get_double().get(x) != simdjson::SUCCESS) x = refused_number();
        obey(rules::float_range(x));
        return static_cast<float>(x);
    }

    float coordinate() {
        const float x = number();
        obey(rules::coordinate(x));
        return x;
    }

    float non_negative() {
        const float x = number();
        obey(rules::non_negative(x));
        return x;
    }

    float color_component() {
        const float x = number();
        obey(rules::color_component(x));
        return x;
    }

    // A length (a radius, a height, a distance): > 0 first, so that a negative one is
    // not told a bound of -1e9.
    float positive_coordinate() {
        const float x = number();
        obey(rules::positive(x));
        obey(rules::radius_range(x));
        return x;
    }

    // As in nlohmann, which read the files before: an integer is a literal with no
    // fraction and no exponent, and one beyond 64 bits is none.
    int integer(int lo, int hi) {
        if (type() != od::json_type::number || value_.raw_json_token().find_first_of(".eE") != std::string_view::npos)
            fail("must be an integer");
        std::int64_t x = 0;
        if (value_.get_int64().get(x) == simdjson::SUCCESS) {
            if (x < lo || x > hi) fail(range_problem(lo, hi));
            return static_cast<int>(x);
        }
        std::uint64_t beyond_int64 = 0;
        if (value_.get_uint64().get(beyond_int64) != simdjson::SUCCESS) fail("must be an integer");
        fail(range_problem(lo, hi));
    }

    bool boolean() {
        if (type() != od::json_type::boolean) fail("must be true or false");
        return take(value_.get_bool());
    }

    std::string_view text() const { return text_; }
    std::string_view string() { return take(value_.get_string()); }
    bool is_string() { return type() == od::json_type::string; }
    bool is_boolean() { return type() == od::json_type::boolean; }
    bool is_array() { return type() == od::json_type::array; }

    // The index of the string among `choices`, which the message lists.
    template <std::size_t N>
    std::size_t choice(const Keys<N> &choices) {
        std::string quoted;
        for (std::size_t k = 0; k < N; ++k) quoted += (k == 0 ? "\"" : k + 1 == N ? " or \"" : ", \"") + std::string(choices[k]) + "\"";
        if (type() != od::json_type::string) fail("must be " + quoted);
        const std::string_view text = take(value_.get_string());
        for (std::size_t k = 0; k < N; ++k)
            if (text == choices[k]) return k;
        fail("must be " + quoted);
    }

    glm::vec3 vec3(float (Field::*component)() = &Field::number) {
        if (type() != od::json_type::array || take(value_.count_elements()) != 3) fail("must be an array of 3 numbers");
        glm::vec3 v;
        int index = 0;
        for (auto element : take(value_.get_array())) {
            const Path path{path_, {}, std::size_t(index), true};
            Field field(*source_, &path, take(std::move(element)));
            v[index++] = (field.*component)();
        }
        return v;
    }

    // Keep the text too, for a rule checked after the object.
    glm::vec3 vec3_keeping(std::string_view &text, float (Field::*component)() = &Field::number) {
        text = text_;
        return vec3(component);
    }
    float number_keeping(std::string_view &text) {
        text = text_;
        return number();
    }
    float positive_coordinate_keeping(std::string_view &text) {
        text = text_;
        return positive_coordinate();
    }

    void obey(const char *problem) const {
        if (problem != nullptr) fail(problem);
    }

private:
    std::size_t counted(std::size_t limit) {
        if (type() != od::json_type::array) fail("must be an array");
        const std::size_t count = take(value_.count_elements());
        if (count > limit) fail("must have at most " + std::to_string(limit) + " entries", std::to_string(count));
        return count;
    }

    template <class Read>
    void for_each(Read &&read) {
        std::size_t index = 0;
        for (auto element : take(value_.get_array())) {
            const Path path{path_, {}, index++, true};
            Field field(*source_, &path, take(std::move(element)));
            read(field);
        }
    }

    template <class T>
    T take(simdjson::simdjson_result<T> &&result) const {
        T value;
        if (const simdjson::error_code error = std::move(result).get(value)) source_->invalid(error, text_.data());
        return value;
    }

    od::json_type type() { return take(value_.type()); }

    // A literal simdjson refuses is either invalid JSON, which check() reports, or one
    // that nlohmann reads (json_diagnosis.h). simdjson skips it, unread, when it moves on.
    double refused_number() {
        source_->check();
        return read_number(value_.raw_json_token());
    }

    // Compared byte for byte first; an escaped spelling such as "ba\u0073e" is still "base".
    template <std::size_t N>
    std::size_t key_index(od::field &member, const Keys<N> &known) const {
        static_assert(N <= 32, "the keys seen are bits of an unsigned");
        for (std::size_t k = 0; k < N; ++k)
            if (member.key().unsafe_is_equal(known[k])) return k;
        const std::string_view key = take(member.unescaped_key());
        for (std::size_t k = 0; k < N; ++k)
            if (key == known[k]) return k;
        const Path path{path_, key, 0, false};
        const std::optional<std::string_view> meant = nearest_key(key, known);
        source_->reject(&path, "is not a known key" + (meant ? ": did you mean " + std::string(*meant) + "?" : "") +
                                   " (known: " + list(known) + ")");
    }

    const Source *source_;
    const Path *path_;
    od::value value_;
    std::string_view text_;
};

bool parallel(glm::dvec3 a, glm::dvec3 b) {
    return glm::length(glm::cross(glm::normalize(a), glm::normalize(b))) < 1e-6;
}

// An up for a camera looking along `view`: the axis least along it (z, then x, on a tie),
// which is never parallel to it.
const char *axis_across(glm::dvec3 view) {
    const glm::dvec3 a = glm::abs(view);
    if (a.z <= a.x && a.z <= a.y) return "[0,0,1]";
    return a.x <= a.y ? "[1,0,0]" : "[0,1,0]";
}

CameraDesc read_camera(Field &field) {
    constexpr const auto &known = scene_keys::kCamera;
    constexpr std::size_t kEye = index(known, "eye"), kTarget = index(known, "target"), kUp = index(known, "up"),
                          kFov = index(known, "fov"), kProjection = index(known, "projection"),
                          kHeight = index(known, "height");
    CameraDesc camera;
    std::string_view target_text, up_text, fov_text, height_text;
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kEye: camera.eye = member.vec3(&Field::coordinate); break;
        case kTarget: camera.target = member.vec3_keeping(target_text, &Field::coordinate); break;
        case kUp:
            camera.up = member.vec3_keeping(up_text);
            if (camera.up == glm::vec3(0)) member.fail("must not be the zero vector");
            break;
        case kFov:
            camera.fov_degrees = member.number_keeping(fov_text);
            if (!(camera.fov_degrees > 0 && camera.fov_degrees < 180)) member.fail("must be > 0 and < 180");
            break;
        case kProjection: camera.projection = Projection(member.choice(scene_keys::kProjections)); break;
        case kHeight: camera.height = member.positive_coordinate_keeping(height_text); break;
        }
    });
    field.require(seen, known, {kEye, kTarget});
    if (camera.target == camera.eye) field.fail_member(known[kTarget], target_text, "must differ from camera.eye");
    const glm::dvec3 view = glm::dvec3(camera.target) - glm::dvec3(camera.eye);
    if (parallel(glm::dvec3(camera.up), view)) {
        static constexpr const char *kRule = "must not be parallel to the view direction (target - eye)";
        if (seen & (1u << kUp)) field.fail_member(known[kUp], up_text, kRule);
        // The default is checked too, but the file never said it: say what to write.
        field.fail_member(known[kUp], std::string("(default [0,1,0]) ") + kRule + ": set camera.up, for example to " +
                                    axis_across(view));
    }
    if (camera.projection == Projection::orthographic) {
        field.require(seen, known, {kHeight});
        if (seen & (1u << kFov)) field.fail_member(known[kFov], fov_text, "is for the perspective projection only");
    } else if (seen & (1u << kHeight)) {
        field.fail_member(known[kHeight], height_text, "is for the orthographic projection only");
    }
    return camera;
}

ImageDesc read_image(Field &field) {
    constexpr const auto &known = scene_keys::kImage;
    constexpr std::size_t kWidth = index(known, "width"), kHeight = index(known, "height"), kSpp = index(known, "spp");
    ImageDesc image;
    field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kWidth: image.width = member.integer(1, kMaxImageSide); break;
        case kHeight: image.height = member.integer(1, kMaxImageSide); break;
        case kSpp: image.spp = member.integer(1, kMaxSpp); break;
        }
    });
    return image;
}

// A directional light ("direction") or a point light ("position", with "falloff").
LightDesc read_light(Field &field) {
    constexpr const auto &known = scene_keys::kLight;
    constexpr std::size_t kDirection = index(known, "direction"), kColor = index(known, "color"),
                          kSpace = index(known, "space"), kPosition = index(known, "position"),
                          kFalloff = index(known, "falloff");
    LightDesc light;
    std::string_view position_text, falloff_text;
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kDirection:
            light.direction = member.vec3();
            if (light.direction == glm::vec3(0)) member.fail("must not be the zero vector");
            break;
        case kColor: light.color = member.vec3(&Field::color_component); break;
        case kSpace: light.space = LightSpace(member.choice(scene_keys::kLightSpaces)); break;
        case kPosition: light.position = member.vec3_keeping(position_text, &Field::coordinate); break;
        case kFalloff: falloff_text = member.text(); light.falloff = Falloff(member.choice(scene_keys::kFalloffs)); break;
        }
    });
    light.positional = (seen & (1u << kPosition)) != 0;
    if (light.positional && (seen & (1u << kDirection)))
        field.fail_member(known[kPosition], position_text, "and direction exclude each other: a light is a point or has a direction");
    if (!light.positional) {
        if (seen & (1u << kFalloff)) field.fail_member(known[kFalloff], falloff_text, "is for a point light (one with a position) only");
        if ((seen & (1u << kDirection)) == 0) field.fail_member(known[kDirection], "is missing (or give a position, for a point light)");
    }
    return light;
}

// "ambient_occlusion": {"samples": S, "distance": D}, or true for 16 samples at the
// automatic distance, or false.
OcclusionDesc read_occlusion(Field &field) {
    constexpr const auto &known = scene_keys::kOcclusion;
    constexpr std::size_t kSamples = index(known, "samples"), kDistance = index(known, "distance");
    OcclusionDesc occlusion;
    if (field.is_boolean()) {
        if (field.boolean()) occlusion.samples = kDefaultOcclusionSamples;
        return occlusion;
    }
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kSamples: occlusion.samples = member.integer(1, kMaxOcclusionSamples); break;
        case kDistance: occlusion.distance = member.positive_coordinate(); break;
        }
    });
    field.require(seen, known, {kSamples});
    return occlusion;
}

MaterialDesc read_material(Field &field) {
    constexpr const auto &known = scene_keys::kMaterial;
    constexpr std::size_t kSpecular = index(known, "specular"), kShininess = index(known, "shininess");
    MaterialDesc material;
    field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kSpecular: material.specular = member.color_component(); break;
        case kShininess: material.shininess = member.integer(1, kMaxShininess); break;
        }
    });
    return material;
}

// "fog": {"start": A, "end": B, "color": C}, or true (or an object without start and
// end) for the bounding sphere's, or false.
FogDesc read_fog(Field &field) {
    constexpr const auto &known = scene_keys::kFog;
    constexpr std::size_t kStart = index(known, "start"), kEnd = index(known, "end"), kColor = index(known, "color");
    FogDesc fog;
    if (field.is_boolean()) {
        fog.enabled = fog.automatic = field.boolean();
        return fog;
    }
    std::string_view start_text;
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kStart: start_text = member.text(); fog.start = member.non_negative(); break;
        case kEnd: fog.end = member.non_negative(); break;
        case kColor: fog.has_color = true; fog.color = member.vec3(&Field::color_component); break;
        }
    });
    fog.enabled = true;
    const bool has_start = (seen & (1u << kStart)) != 0, has_end = (seen & (1u << kEnd)) != 0;
    fog.automatic = !has_start && !has_end;
    if (has_start != has_end) field.require(seen, known, {kStart, kEnd});
    if (fog.start > fog.end)
        field.fail_member(known[kStart], start_text, "must be <= fog.end (" + shortest_text(fog.end) + ")");
    return fog;
}

// A colour, or "transparent".
void read_background(Field &field, Scene &scene) {
    if (field.is_array()) {
        scene.background = field.vec3(&Field::color_component);
        return;
    }
    if (!field.is_string() || field.string() != scene_keys::kTransparent)
        field.fail("must be an array of 3 numbers or \"" + std::string(scene_keys::kTransparent) + "\"");
    scene.transparent = true;
}

// An end as "caps" states it: true (flat), false (none) or its name.
End read_end(Field &field) {
    if (field.is_boolean()) return field.boolean() ? End::flat : End::open;
    if (!field.is_string()) field.fail("must be true, false, \"flat\", \"round\" or \"none\"");
    return End(field.choice(scene_keys::kEnds));
}

// "caps": one end for both, or a pair: a cylinder's [base, top], a tube's [first, last].
Ends read_ends(Field &field, const char *pair = "(base, top)") {
    if (!field.is_array()) {
        const End both = read_end(field);
        return {both, both};
    }
    const auto ends = field.array_of<std::vector<End>>(2, 1, read_end);
    if (ends.size() != 2) field.fail(std::string("must be an array of 2 ends ") + pair);
    return {ends[0], ends[1]};
}

// "radii": [base, top], each >= 0.
void read_radii(Field &field, CylinderDesc &cylinder, std::string_view &text) {
    text = field.text();
    const auto radii = field.array_of<std::vector<float>>(2, 1, [](Field &r) {
        const float x = r.coordinate();
        r.obey(rules::non_negative(x));
        return x;
    });
    if (radii.size() != 2) field.fail("must be an array of 2 numbers (base, top)");
    cylinder.radius = radii[0];
    cylinder.top_radius = radii[1];
}

CylinderDesc read_cylinder(Field &field) {
    constexpr const auto &known = scene_keys::kCylinder;
    constexpr std::size_t kBase = index(known, "base"), kTop = index(known, "top"), kRadius = index(known, "radius"),
                          kRadii = index(known, "radii"), kColor = index(known, "color"),
                          kCaps = index(known, "caps"), kSpecular = index(known, "specular"),
                          kObject = index(known, "object");
    CylinderDesc cylinder;
    std::string_view top_text, radii_text;
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kBase: cylinder.base = member.vec3(&Field::coordinate); break;
        case kTop: cylinder.top = member.vec3_keeping(top_text, &Field::coordinate); break;
        case kRadius: cylinder.radius = member.positive_coordinate(); break;
        case kRadii: read_radii(member, cylinder, radii_text); break;
        case kColor: cylinder.color = member.vec3(&Field::color_component); break;
        case kCaps: cylinder.ends = read_ends(member); break;
        case kSpecular: cylinder.specular = member.color_component(); break;
        case kObject: cylinder.object = std::uint32_t(member.integer(0, int(kMaxCylinders) - 1)); break;
        }
    });
    const bool has_radius = (seen & (1u << kRadius)) != 0, has_radii = (seen & (1u << kRadii)) != 0;
    if (has_radius && has_radii) field.fail_member(known[kRadii], radii_text, "must not be given with \"radius\"");
    field.require(seen, known, {kBase, kTop, has_radii ? kRadii : kRadius});
    if (const char *problem = rules::distinct_ends(cylinder.base, cylinder.top, cylinder.ends))
        field.fail_member(known[kTop], top_text, problem);
    if (has_radii) {
        if (const char *problem = rules::radii(cylinder.radius, cylinder.top_radius, cylinder.sphere()))
            field.fail_member(known[kRadii], radii_text, problem);
    }
    return cylinder;
}

// The shortest valid entries, {"direction":[1,0,0]},
// {"base":[0,0,0],"top":[0,0,1],"radius":1}, [0,0,0] and 1, in bytes.
constexpr std::size_t kShortestLight = 23;
constexpr std::size_t kShortestCylinder = 42;
constexpr std::size_t kShortestVec3 = 7;
constexpr std::size_t kShortestNumber = 1;

// A tube's pieces, each of object `number` (its place among the file's tubes) until
// append_tubes puts them after the cylinders.
void read_tube(Field &field, std::uint32_t number, LargeVector<CylinderDesc> &pieces) {
    constexpr const auto &known = scene_keys::kTube;
    constexpr std::size_t kPoints = index(known, "points"), kRadius = index(known, "radius"),
                          kRadii = index(known, "radii"), kColor = index(known, "color"),
                          kColors = index(known, "colors"), kCaps = index(known, "caps"),
                          kSpecular = index(known, "specular");
    std::vector<glm::vec3> points, colors{CylinderDesc().color};
    std::vector<float> radii;
    Ends caps = kTubeCaps;
    float specular = -1;
    std::string_view radii_text, colors_text;
    const auto vec3 = [](float (Field::*component)()) { return [component](Field &v) { return v.vec3(component); }; };
    const unsigned seen = field.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kPoints:
            points = member.array_of<std::vector<glm::vec3>>(kMaxCylinders, kShortestVec3, vec3(&Field::coordinate));
            if (points.empty()) member.fail("must have at least 1 point");
            break;
        case kRadius: radii = {member.positive_coordinate()}; break;
        case kRadii:
            radii_text = member.text();
            radii = member.array_of<std::vector<float>>(kMaxCylinders, kShortestNumber,
                                                        [](Field &r) { return r.positive_coordinate(); });
            break;
        case kColor: colors = {member.vec3(&Field::color_component)}; break;
        case kColors:
            colors_text = member.text();
            colors = member.array_of<std::vector<glm::vec3>>(kMaxCylinders, kShortestVec3, vec3(&Field::color_component));
            break;
        case kCaps: caps = read_ends(member, "(first, last)"); break;
        case kSpecular: specular = member.color_component(); break;
        }
    });
    const auto has = [seen](std::size_t key) { return (seen & (1u << key)) != 0; };
    if (has(kRadius) && has(kRadii)) field.fail_member(known[kRadii], radii_text, "must not be given with \"radius\"");
    if (has(kColor) && has(kColors)) field.fail_member(known[kColors], colors_text, "must not be given with \"color\"");
    field.require(seen, known, {kPoints, has(kRadii) ? kRadii : kRadius});
    const std::size_t n = points.size(), segments = std::max<std::size_t>(n - 1, 1);
    if (has(kRadii) && radii.size() != n)
        field.fail_member(known[kRadii], radii_text, "must have " + std::to_string(n) + " entries, one a point");
    if (has(kColors) && colors.size() != n && colors.size() != segments)
        field.fail_member(known[kColors], colors_text, "must have " + std::to_string(n) + " entries (one a point) or " +
                                                           std::to_string(segments) + " (one a segment)");
    // One value stands for every point.
    const auto at = [](const auto &values) { return [&values](std::size_t i) { return values[values.size() == 1 ? 0 : i]; }; };
    append_tube(n, at(points), at(radii), at(colors), caps, specular, number, pieces);
}

// A defaults file (--scene-defaults) is a scene file without cylinders: `seen` tells
// which of its keys replace the defaults.
enum class Role { scene, defaults };
constexpr const auto &kSceneKeys = scene_keys::kScene;
constexpr std::size_t kVersion = index(kSceneKeys, "version"), kCamera = index(kSceneKeys, "camera"),
                      kImage = index(kSceneKeys, "image"), kBackground = index(kSceneKeys, "background"),
                      kAmbient = index(kSceneKeys, "ambient"), kLights = index(kSceneKeys, "lights"),
                      kShadows = index(kSceneKeys, "shadows"), kCylinders = index(kSceneKeys, "cylinders"),
                      kOcclusion = index(kSceneKeys, "ambient_occlusion"), kMaterial = index(kSceneKeys, "material"),
                      kFog = index(kSceneKeys, "fog"), kTubes = index(kSceneKeys, "tubes");

// The pieces of the tubes, read with the settings, follow the cylinders: their indices
// come after every cylinder's, and each tube's object after every object a cylinder
// names, so no two surfaces share one.
void append_tubes(Scene &scene, LargeVector<CylinderDesc> &&pieces, const std::string &name) {
    if (pieces.empty()) return;
    const std::uint64_t total = std::uint64_t(scene.cylinders.size()) + pieces.size();
    if (total > kMaxCylinders)
        throw InputError(name + ": cylinders and the pieces of tubes must be at most " + std::to_string(kMaxCylinders) +
                         " together, got " + std::to_string(total));
    std::uint64_t first = 0;
    for (const CylinderDesc &c : scene.cylinders)
        if (c.object != kOwnObject) first = std::max<std::uint64_t>(first, c.object + 1ull);
    if (first + pieces.back().object >= kMaxCylinders)
        throw InputError(name + ": the objects of the tubes, after the cylinders' (" + std::to_string(first) +
                         "), must be at most " + std::to_string(kMaxCylinders - 1) + ", got " +
                         std::to_string(first + pieces.back().object));
    for (CylinderDesc &piece : pieces) piece.object += std::uint32_t(first);
    scene.cylinders.insert(scene.cylinders.end(), pieces.begin(), pieces.end());
}

Scene read_scene(Field &root, Role role, unsigned &seen, LargeVector<CylinderDesc> &pieces) {
    constexpr const auto &known = kSceneKeys;
    Scene scene;
    seen = root.members(known, [&](std::size_t key, Field &member) {
        switch (key) {
        case kVersion: member.integer(1, 1); break;  // only a check: version 1 is the one format there is
        case kCamera: scene.camera = read_camera(member); break;  // without it, the scene is framed
        case kImage: scene.image = read_image(member); break;
        case kBackground: read_background(member, scene); break;
        case kAmbient: scene.ambient = member.color_component(); break;
        case kLights: scene.lights = member.array_of<std::vector<LightDesc>>(kMaxLights, kShortestLight, read_light); break;
        case kShadows: scene.shadows = member.boolean(); break;
        case kCylinders:
            if (role == Role::defaults) member.fail("must not be in a defaults file, which holds no geometry");
            scene.cylinders = member.array_of<LargeVector<CylinderDesc>>(kMaxCylinders, kShortestCylinder, read_cylinder);
            break;
        case kOcclusion: scene.occlusion = read_occlusion(member); break;
        case kMaterial: scene.material = read_material(member); break;
        case kFog: scene.fog = read_fog(member); break;
        case kTubes: {
            if (role == Role::defaults) member.fail("must not be in a defaults file, which holds no geometry");
            std::uint32_t number = 0;
            member.each(kMaxCylinders, [&](Field &tube) { read_tube(tube, number++, pieces); });
            break;
        }
        }
    });
    if (role == Role::scene) root.require(seen, known, {kCylinders});
    scene.has_camera = (seen & (1u << kCamera)) != 0;
    return scene;
}

// simdjson reads up to SIMDJSON_PADDING bytes past the end of the text it parses. Here
// they are zeros inside the string's size: bytes past size() are the string's to
// read only up to its terminating NUL, whatever its capacity.
class PaddedText {
public:
    PaddedText() = default;
    // Bytes that end in SIMDJSON_PADDING bytes of padding, as read_file() gives them.
    explicit PaddedText(std::string bytes) : bytes_(std::move(bytes)) {}

    // The concatenation of `parts`, padded, in the memory the text had before.
    void assign(std::initializer_list<std::string_view> parts) {
        std::size_t size = simdjson::SIMDJSON_PADDING;
        for (std::string_view part : parts) size += part.size();
        bytes_.clear();
        bytes_.reserve(size);
        for (std::string_view part : parts) bytes_.append(part);
        bytes_.append(simdjson::SIMDJSON_PADDING, '\0');
    }

    std::string_view text() const { return {bytes_.data(), bytes_.size() - simdjson::SIMDJSON_PADDING}; }

    // The text from `offset` on, for simdjson, with the padding after it.
    simdjson::padded_string_view json(std::size_t offset = 0) const {
        return simdjson::padded_string_view(bytes_.data() + offset, text().size() - offset, bytes_.size() - offset);
    }

private:
    std::string bytes_ = std::string(simdjson::SIMDJSON_PADDING, '\0');
};

PaddedText padded(std::initializer_list<std::string_view> parts) {
    PaddedText text;
    text.assign(parts);
    return text;
}

// `pieces`, where given, receives the tubes' pieces for the caller to append after
// cylinders it reads itself; else they are appended here.
Scene parse_padded(const PaddedText &padded_text, const std::string &name, bool partial = false,
                   Role role = Role::scene, unsigned *keys_seen = nullptr,
                   LargeVector<CylinderDesc> *pieces = nullptr) {
    const std::string_view text = padded_text.text();
    // simdjson indexes a text with 32-bit offsets.
    if (text.size() > simdjson::SIMDJSON_MAXSIZE_BYTES)
        throw InputError(name + ": is " + std::to_string(text.size()) + " bytes, more than the 4 GiB a scene may be");
    const Source source(text, name, partial);
    if (text.find('\0') != std::string_view::npos) source.check();
    // nlohmann skipped a byte order mark; simdjson leaves that to its caller.
    const std::size_t bom = text.starts_with("\xEF\xBB\xBF") ? 3 : 0;
    const simdjson::padded_string_view json = padded_text.json(bom);
    od::parser parser;
    od::document document;
    if (const auto error = parser.iterate(json).get(document)) source.invalid(error, nullptr);
    od::json_type type;
    if (const auto error = document.type().get(type)) source.invalid(error, nullptr);
    if (type != od::json_type::object)
        source.reject_showing(nullptr, "must be an object", json);
    od::value value;
    if (const auto error = document.get_value().get(value)) source.invalid(error, nullptr);
    Field root(source, nullptr, value);
    unsigned seen = 0;
    LargeVector<CylinderDesc> tube_pieces;
    Scene scene = read_scene(root, role, seen, tube_pieces);
    if (keys_seen != nullptr) *keys_seen = seen;
    // Past the root's closing brace, only whitespace may follow.
    const char *rest = nullptr;
    if (document.current_location().get(rest) == simdjson::SUCCESS) source.invalid(simdjson::TRAILING_CONTENT, rest);
    if (pieces != nullptr) *pieces = std::move(tube_pieces);
    else append_tubes(scene, std::move(tube_pieces), name);
    return scene;
}

// ---- The cylinders array on every core ------------------------------------------
// A scene of 10^6 cylinders is about 190 MB of JSON. simdjson reads a document on one
// thread, with an index of 4 bytes a token, as large as the file itself. So the
// top-level "cylinders" array is cut at its records into chunks, each parsed on its own
// (with a small index) by the next free thread, and the rest of the file, with the
// array left empty, goes through the ordinary path. Any doubt on the way sends the
// whole file down that path, which alone explains errors: what is accepted and what
// each message says stay exactly as they are.

bool json_space(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

std::size_t skip_space(std::string_view text, std::size_t i) {
    while (i < text.size() && json_space(text[i])) ++i;
    return i;
}

// Where the contents of an array or object end: just before the bracket that closes
// the one whose contents start at `begin`. npos when the text ends first.
std::size_t closing_bracket(std::string_view text, std::size_t begin) {
    int depth = 0;
    for (std::size_t i = begin; i < text.size(); ++i) {
        switch (text[i]) {
        case '"':
            for (++i; i < text.size() && text[i] != '"'; ++i) i += text[i] == '\\';
            break;
        case '[': case '{': ++depth; break;
        case ']': case '}':
            if (depth-- == 0) return i;
            break;
        default: break;
        }
    }
    return std::string_view::npos;
}

// The contents of the root object's "cylinders" array, [begin, end).
struct Span {
    std::size_t begin;
    std::size_t end;
};

// Where the array's contents start: just after the '[' of the root object's key
// "cylinders", found by a scan of what comes before it. npos when there is none.
std::size_t cylinders_array_begin(std::string_view text) {
    static constexpr std::string_view kKey = "cylinders";
    int depth = 0;
    for (std::size_t i = 0; i < text.size(); ++i) {
        switch (text[i]) {
        case '"': {
            const std::size_t start = ++i;
            for (; i < text.size() && text[i] != '"'; ++i) i += text[i] == '\\';
            if (depth != 1 || text.substr(start, i - start) != kKey) break;
            std::size_t j = skip_space(text, i + 1);
            if (j < text.size() && text[j] == ':') j = skip_space(text, j + 1);
            if (j < text.size() && text[j] == '[') return j + 1;
            break;
        }
        case '[': case '{': ++depth; break;
        case ']': case '}': --depth; break;
        default: break;
        }
    }
    return std::string_view::npos;
}

// Where the array ends if it is the root object's last value, as every writer of scenes
// puts it: the text ends in ']' and '}'. A wrong guess is caught by the chunks' parse.
std::size_t array_end_if_last(std::string_view text, std::size_t begin) {
    std::size_t last = text.size();
    while (last > begin && json_space(text[last - 1])) --last;
    if (last == begin || text[--last] != '}') return std::string_view::npos;
    while (last > begin && json_space(text[last - 1])) --last;
    return last > begin && text[last - 1] == ']' ? last - 1 : std::string_view::npos;
}

// A run of whole records of the array, and how many there are.
struct Chunk {
    std::string_view text;
    std::size_t first;  // index of its first record in the array
    std::size_t count;
};

// Cut after a '}' and its ',': a record of a valid array holds no other brace, as its
// only strings are known keys. Records are counted by their '{'.
std::vector<Chunk> cut_into_chunks(std::string_view contents, std::size_t chunk_bytes) {
    std::vector<Chunk> chunks;
    std::size_t start = skip_space(contents, 0), first = 0;
    while (start < contents.size()) {
        std::size_t end = contents.size();
        if (contents.size() - start > chunk_bytes) {
            const std::size_t brace = contents.find('}', start + chunk_bytes);
            const std::size_t comma = brace == std::string_view::npos ? brace : skip_space(contents, brace + 1);
            if (comma < contents.size() && contents[comma] == ',') end = brace + 1;
        }
        const std::string_view text = contents.substr(start, end - start);
        std::size_t count = 0;
        for (const char *p = text.data(), *stop = p + text.size();
             (p = static_cast<const char *>(std::memchr(p, '{', std::size_t(stop - p)))) != nullptr; ++p) {
            ++count;
        }
        chunks.push_back({text, first, count});
        first += count;
        if (end == contents.size()) break;
        start = skip_space(contents, contents.find(',', end) + 1);
        if (start == contents.size()) throw ReadWhole{};  // a comma with no record after it
    }
    return chunks;
}

// One thread's parser and the chunk it reads, made a document: "[" + records + "]".
struct ChunkReader {
    od::parser parser;
    PaddedText document;

    void read(const Chunk &chunk, const std::string &name, CylinderDesc *out) {
        if (chunk.text.find('\0') != std::string_view::npos) throw ReadWhole{};
        document.assign({"[", chunk.text, "]"});
        const Source source(document.text(), name, true);
        od::document doc;
        od::array records;
        if (parser.iterate(document.json()).get(doc) || doc.get_array().get(records)) throw ReadWhole{};
        std::size_t index = 0;
        for (auto element : records) {
            od::value value;
            if (element.get(value) || index == chunk.count) throw ReadWhole{};
            const Path path{nullptr, {}, index, true};
            Field field(source, &path, value);
            out[index++] = read_cylinder(field);
        }
        const char *rest = nullptr;  // found only when something follows the array
        if (index != chunk.count || doc.current_location().get(rest) == simdjson::SUCCESS) throw ReadWhole{};
    }
};

// The chunks on `threads` threads, each taking the next one left.
void read_chunks(const std::vector<Chunk> &chunks, const std::string &name, unsigned threads, CylinderDesc *out) {
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    auto work = [&] {
        ChunkReader reader;
        for (std::size_t i = next++; i < chunks.size() && !failed; i = next++) {
            try {
                reader.read(chunks[i], name, out + chunks[i].first);
            } catch (const ReadWhole &) {
                failed = true;
            }
        }
    };
    {
        std::vector<std::jthread> pool;
        for (unsigned t = 1; t < std::min<std::size_t>(threads, chunks.size()); ++t) pool.emplace_back(work);
        work();
    }
    if (failed) throw ReadWhole{};
}

// The scene with its array read in chunks, or nothing when the array is too small to
// be worth it or any doubt arose.
std::optional<Scene> parse_in_chunks(std::string_view text, const std::string &name, const ParseOptions &options,
                                     std::size_t begin, std::size_t end) {
    const std::string_view contents = text.substr(begin, end - begin);
    if (contents.size() <= options.chunk_bytes) return std::nullopt;
    try {
        const std::vector<Chunk> chunks = cut_into_chunks(contents, options.chunk_bytes);
        const std::size_t count = chunks.empty() ? 0 : chunks.back().first + chunks.back().count;
        if (count > kMaxCylinders) return std::nullopt;  // the ordinary path says so
        LargeVector<CylinderDesc> pieces;
        Scene scene =
            parse_padded(padded({text.substr(0, begin), text.substr(end)}), name, true, Role::scene, nullptr, &pieces);
        scene.cylinders.resize(count);
        unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
        read_chunks(chunks, name, threads, scene.cylinders.data());
        append_tubes(scene, std::move(pieces), name);
        return scene;
    } catch (const ReadWhole &) {
        return std::nullopt;
    }
}

std::optional<Scene> parse_in_chunks(std::string_view text, const std::string &name, const ParseOptions &options) {
    if (text.size() > simdjson::SIMDJSON_MAXSIZE_BYTES) return std::nullopt;
    const std::size_t begin = cylinders_array_begin(text);
    if (begin == std::string_view::npos) return std::nullopt;
    const std::size_t last = array_end_if_last(text, begin);
    if (last != std::string_view::npos) {
        if (std::optional<Scene> scene = parse_in_chunks(text, name, options, begin, last)) return scene;
    }
    const std::size_t end = closing_bracket(text, begin);
    if (end == std::string_view::npos || end == last) return std::nullopt;
    return parse_in_chunks(text, name, options, begin, end);
}

// ---- A share of the cylinders, streamed ------------------------------------------
// A rank of a split render keeps a share of the cylinders of a file larger than its
// memory. The file is read twice in windows, by a scanner that follows strings,
// escapes and nesting: first to count the records of the root's "cylinders" array and
// keep the text around it (the settings), then to keep the share's records, parsed in
// chunks by ChunkReader as the whole-file path does. The records of other shares are
// skipped unparsed, so only the structure and the kept records are checked.

constexpr std::size_t kWindowBytes = std::size_t(4) << 20;
constexpr std::size_t kMaxSettingsBytes = std::size_t(64) << 20;
// The array's contents become as many newlines and spaces in the settings, so that a
// position after the array is the file's; past this many bytes, one space.
constexpr std::uint64_t kMaxFillerBytes = std::uint64_t(16) << 20;

// Where a record starts, as nlohmann counts: lines from 1, the column 1-based in bytes.
struct Place {
    std::uint64_t line = 1;
    std::uint64_t column = 1;
};

// What a pass keeps of the file, handed on in runs of bytes.
class RecordSink {
public:
    virtual ~RecordSink() = default;
    virtual void settings(std::string_view text) = 0;
    virtual void begin(std::size_t index, Place place) = 0;  // of a record, whose bytes follow
    virtual void bytes(std::string_view text) = 0;
    virtual void end() = 0;
};

// Bytes that change nothing for the scanner: inside a record's string, all but a
// quote, a backslash and a newline; elsewhere inside a record, all but those and
// brackets. Most of the file, skipped a table look-up a byte.
constexpr std::array<bool, 256> plain_bytes(std::string_view special) {
    std::array<bool, 256> plain{};
    plain.fill(true);
    for (char c : special) plain[static_cast<unsigned char>(c)] = false;
    return plain;
}
constexpr std::array<bool, 256> kPlainInString = plain_bytes("\"\\\n");
constexpr std::array<bool, 256> kPlainInRecord = plain_bytes("\"\\\n[]{}");

class ArrayScanner {
public:
    ArrayScanner(const std::string &name, RecordSink &sink) : name_(name), sink_(sink) {}

    void feed(std::string_view window) {
        run_ = 0;
        for (std::size_t i = skip_plain(window, 0); i < window.size(); i = skip_plain(window, i + 1)) {
            const Kind kind = step(window[i], offset_ + i);
            if (kind != kind_) switch_to(kind, window, i);
        }
        flush(window, window.size());
        offset_ += window.size();
    }

    // At the end of the file: the number of records.
    std::size_t finish() const {
        if (phase_ == Phase::array)
            throw InputError(name_ + ": invalid JSON: the cylinders array opened at line " +
                             std::to_string(array_place_.line) + ", column " + std::to_string(array_place_.column) +
                             " is not closed by the end of the file");
        return count_;
    }
    bool found_array() const { return phase_ != Phase::before; }

private:
    enum class Phase { before, array, after };
    enum class Kind { settings, record, gap };  // a byte of the text around the array, of a record, or between
    enum class Key { none, name, colon };
    static constexpr std::string_view kKey = "cylinders";

    Place place(std::uint64_t at) const { return {line_, at - line_start_ + 1}; }

    // From `i`, the first byte step() must see.
    std::size_t skip_plain(std::string_view window, std::size_t i) {
        if (phase_ != Phase::array || !in_record_ || escape_ || (inner_ == 0 && !in_string_)) return i;
        const std::array<bool, 256> &plain = in_string_ ? kPlainInString : kPlainInRecord;
        const std::size_t from = i;
        while (i < window.size() && plain[static_cast<unsigned char>(window[i])]) ++i;
        contents_tail_ += i - from;
        return i;
    }

    Kind step(char c, std::uint64_t at) {
        if (c == '\n') {
            ++line_;
            line_start_ = at + 1;
        }
        if (phase_ == Phase::array) {
            if (c == '\n') ++contents_newlines_, contents_tail_ = 0;
            else ++contents_tail_;
        }
        if (in_string_) {
            if (escape_) escape_ = false;
            else if (c == '\\') escape_ = true;
            else if (c == '"') end_string();
            else if (key_.size() <= kKey.size()) key_ += c;
            return kind_;
        }
        if (phase_ == Phase::array) return array_byte(c, at);
        settings_byte(c, at);
        return Kind::settings;
    }

    void end_string() {
        in_string_ = false;
        if (phase_ == Phase::before && depth_ == 1 && key_ == kKey) key_state_ = Key::name;
    }

    // Around the array: the root's key "cylinders", a colon, and the '[' that opens it.
    void settings_byte(char c, std::uint64_t at) {
        if (json_space(c)) return;
        const Key was = key_state_;
        key_state_ = Key::none;
        switch (c) {
        case '"': in_string_ = true, key_.clear(); break;
        case ':': if (was == Key::name) key_state_ = Key::colon; break;
        case '[':
            if (was == Key::colon && phase_ == Phase::before) {
                phase_ = Phase::array;
                array_place_ = place(at);
            } else {
                ++depth_;
            }
            break;
        case '{': ++depth_; break;
        case ']': case '}': --depth_; break;
        default: break;
        }
    }

    Kind array_byte(char c, std::uint64_t at) {
        if (inner_ > 0) {
            if (c == '"') in_string_ = true;
            else if (c == '[' || c == '{') ++inner_;
            else if (c == ']' || c == '}') --inner_;
            return Kind::record;
        }
        if (c == ',' || c == ']') {
            if (!in_record_ && (c == ',' || after_comma_)) comma_without_record(at, c);
            in_record_ = false;
            after_comma_ = c == ',';
            if (c == ',') return Kind::gap;
            --contents_tail_;  // the ']' is not contents
            phase_ = Phase::after;
            return Kind::settings;
        }
        if (!in_record_ && json_space(c)) return Kind::gap;
        if (!in_record_) record_place_ = place(at);
        in_record_ = true;
        if (c == '"') in_string_ = true;
        else if (c == '[' || c == '{') ++inner_;
        return Kind::record;
    }

    [[noreturn]] void comma_without_record(std::uint64_t at, char c) const {
        const Place p = place(at);
        throw InputError(name_ + ": invalid JSON: " +
                         (c == ']' ? "trailing comma in the cylinders array before" : "no record before the comma at") +
                         " line " + std::to_string(p.line) + ", column " + std::to_string(p.column));
    }

    // The bytes [run_, i) go to their kind; a record begins or ends, or the array closes.
    void switch_to(Kind kind, std::string_view window, std::size_t i) {
        flush(window, i);
        if (kind_ == Kind::record) sink_.end();
        if (kind == Kind::record) sink_.begin(count_++, record_place_);
        if (kind == Kind::settings && kind_ != Kind::settings) sink_.settings(filler());
        kind_ = kind;
        run_ = i;
    }

    void flush(std::string_view window, std::size_t to) {
        if (to <= run_) return;
        const std::string_view text = window.substr(run_, to - run_);
        if (kind_ == Kind::settings) sink_.settings(text);
        else if (kind_ == Kind::record) sink_.bytes(text);
    }

    std::string filler() const {
        if (contents_newlines_ + contents_tail_ > kMaxFillerBytes) return " ";
        return std::string(contents_newlines_, '\n') + std::string(contents_tail_, ' ');
    }

    const std::string &name_;
    RecordSink &sink_;
    Phase phase_ = Phase::before;
    Kind kind_ = Kind::settings;
    Key key_state_ = Key::none;
    std::string key_;
    bool in_string_ = false, escape_ = false, in_record_ = false, after_comma_ = false;
    std::int64_t depth_ = 0;  // around the array; the root object's contents are 1
    std::int64_t inner_ = 0;  // within a record
    std::size_t count_ = 0, run_ = 0;
    std::uint64_t offset_ = 0, line_ = 1, line_start_ = 0;
    std::uint64_t contents_newlines_ = 0, contents_tail_ = 0;
    Place array_place_, record_place_;
};

// The first pass: the settings, with the array's contents left out.
class SettingsPass : public RecordSink {
public:
    explicit SettingsPass(const std::string &name) : name_(name) {}
    void settings(std::string_view text) override {
        if (text_.size() + text.size() > kMaxSettingsBytes)
            throw InputError(name_ + ": holds more than 64 MiB outside its cylinders array, the most that a share "
                             "of a scene keeps");
        text_.append(text);
    }
    void begin(std::size_t, Place) override {}
    void bytes(std::string_view) override {}
    void end() override {}
    std::string take() { return std::move(text_); }

private:
    const std::string &name_;
    std::string text_;
};

// The record at `index` read as the whole-file parse reads it, where a chunk of them
// gave doubt: alone, at its line and column (spaces and newlines before it), with the
// path cylinders[index], so that its message, or the value it accepts, is the whole
// parse's.
CylinderDesc read_record(std::string_view record, Place place, std::size_t index, const std::string &name) {
    std::string document = "[";
    if (place.line + place.column <= kMaxFillerBytes) {
        if (place.line > 1) document.append(place.line - 1, '\n').append(place.column - 1, ' ');
        else document.append(place.column - 2, ' ');  // after the array's '[', so at column 2 or later
    }
    document.append(record).append("]");
    const PaddedText text = padded({document});
    const Source source(text.text(), name);
    if (text.text().find('\0') != std::string_view::npos) source.check();
    od::parser parser;
    od::document doc;
    od::array records;
    if (const auto error = parser.iterate(text.json()).get(doc)) source.invalid(error, nullptr);
    if (const auto error = doc.get_array().get(records)) source.invalid(error, nullptr);
    const Path cylinders{nullptr, scene_keys::kScene[kCylinders], 0, false};
    const Path at{&cylinders, {}, index, true};
    CylinderDesc cylinder;
    for (auto element : records) {  // one: the scanner cut the records at their commas
        od::value value;
        if (const auto error = element.get(value)) source.invalid(error, nullptr);
        Field field(source, &at, value);
        cylinder = read_cylinder(field);
    }
    const char *rest = nullptr;
    if (doc.current_location().get(rest) == simdjson::SUCCESS) source.invalid(simdjson::TRAILING_CONTENT, rest);
    return cylinder;
}

// The second pass: the records of [first, end), parsed a chunk at a time.
class SharePass : public RecordSink {
public:
    SharePass(const std::string &name, std::size_t first, std::size_t end, std::size_t chunk_bytes, CylinderDesc *out)
        : name_(name), first_(first), end_(end), chunk_bytes_(chunk_bytes), out_(out) {}

    void settings(std::string_view) override {}
    void begin(std::size_t index, Place place) override {
        index_ = index;
        if (!kept()) return;
        if (!starts_.empty()) text_ += ',';
        starts_.push_back({text_.size(), place});
    }
    void bytes(std::string_view text) override {
        if (kept()) text_.append(text);
    }
    void end() override {
        if (!kept()) return;
        if (text_.size() >= chunk_bytes_ || index_ + 1 == end_) parse();
        if (index_ + 1 == end_) done_ = true;
    }
    // Every record of the share read: the rest of the file is not needed.
    bool done() const { return done_ || first_ == end_; }

private:
    struct Start {
        std::size_t offset;  // in text_
        Place place;
    };

    bool kept() const { return index_ >= first_ && index_ < end_; }

    void parse() {
        const std::size_t first = index_ + 1 - starts_.size();
        try {
            reader_.read({text_, first, starts_.size()}, name_, out_ + (first - first_));
        } catch (const ReadWhole &) {
            read_one_by_one(first);
        }
        text_.clear();
        starts_.clear();
    }

    void read_one_by_one(std::size_t first) const {
        for (std::size_t k = 0; k < starts_.size(); ++k) {
            const std::size_t from = starts_[k].offset;
            const std::size_t to = k + 1 < starts_.size() ? starts_[k + 1].offset - 1 : text_.size();
            out_[first + k - first_] =
                read_record(std::string_view(text_).substr(from, to - from), starts_[k].place, first + k, name_);
        }
    }

    const std::string &name_;
    std::size_t first_, end_, chunk_bytes_;
    CylinderDesc *out_;
    ChunkReader reader_;
    std::string text_;
    std::vector<Start> starts_;
    std::size_t index_ = 0;
    bool done_ = false;
};

struct Descriptor {
    int fd;
    ~Descriptor() {
        if (fd >= 0) ::close(fd);
    }
};

// The file through `scanner` in windows, until `enough` says so. A share is read twice,
// so only a regular file will do.
template <class Enough>
void scan_file(const std::filesystem::path &path, ArrayScanner &scanner, Enough &&enough) {
    const std::string name = path.string();
    const Descriptor file{::open(name.c_str(), O_RDONLY | O_CLOEXEC)};
    const int fd = file.fd;
    if (fd < 0) throw InputError(name + ": cannot open: " + std::strerror(errno));
    struct stat info {};
    if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode))
        throw InputError(name + ": is not a regular file, which a share of a scene must be (it is read twice)");
    std::string window(std::min<std::uint64_t>(kWindowBytes, std::uint64_t(info.st_size) + 1), '\0');
    while (!enough()) {
        const ssize_t got = ::read(fd, window.data(), window.size());
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) throw InputError(name + ": cannot read: " + std::strerror(errno));
        if (got == 0) return;
        scanner.feed(std::string_view(window.data(), std::size_t(got)));
    }
}

// The limit of simdjson's 32-bit offsets, applied while the file is read: a stream
// that never ends (/dev/zero) is refused at it, not held in memory first.
PaddedText read_file(const std::filesystem::path &path) {
    static_assert(simdjson::SIMDJSON_MAXSIZE_BYTES == 0xFFFFFFFF, "the message below states the limit");
    return PaddedText(read_whole_file(path, {simdjson::SIMDJSON_MAXSIZE_BYTES, "the 4 GiB a scene may be"},
                                      simdjson::SIMDJSON_PADDING));
}

void apply_override(const char *flag, std::optional<int> value, int hi, int &target) {
    if (!value) return;
    if (*value < 1 || *value > hi)
        throw InputError(std::string(flag) + " " + range_problem(1, hi) + ", got " + std::to_string(*value));
    target = *value;
}

}  // namespace

Scene parse_scene(std::string_view json_text, const std::string &source, const ParseOptions &options) {
    const PaddedText text = padded({json_text});
    std::optional<Scene> scene = parse_in_chunks(text.text(), source, options);
    if (!scene) scene = parse_padded(text, source);
    try {
        check_materials(*scene);
    } catch (const InputError &e) {
        throw InputError(source + ": " + e.what());
    }
    return std::move(*scene);
}

Scene load_scene(const std::filesystem::path &path, const ParseOptions &options) {
    const PaddedText text = read_file(path);
    const std::string name = path.string();
    std::optional<Scene> scene = parse_in_chunks(text.text(), name, options);
    if (options.report) *options.report = {text.text().size(), scene.has_value()};
    return scene ? std::move(*scene) : parse_padded(text, name);
}

Scene load_scene_share(const std::filesystem::path &path, Share share, const ParseOptions &options) {
    const std::string name = path.string();
    SettingsPass settings(name);
    ArrayScanner counting(name, settings);
    scan_file(path, counting, [] { return false; });
    const std::size_t n = counting.finish();
    LargeVector<CylinderDesc> pieces;
    Scene scene = parse_padded(padded({settings.take()}), name, false, Role::scene, nullptr, &pieces);
    // The tubes' objects follow every cylinder's, which only a whole read sees.
    if (!pieces.empty()) {
        scene = load_scene(path, options);
        keep_share(scene, share);
        return scene;
    }
    if (!counting.found_array()) {  // no array the scanner could see: the settings held it all
        keep_share(scene, share);
        return scene;
    }
    if (n > kMaxCylinders)
        throw InputError(name + ": cylinders must have at most " + std::to_string(kMaxCylinders) + " entries, got " +
                         std::to_string(n));
    const std::size_t first = share.first(n), end = share.end(n);
    scene.cylinders.resize(end - first);
    SharePass keep(name, first, end, options.chunk_bytes, scene.cylinders.data());
    ArrayScanner reading(name, keep);
    scan_file(path, reading, [&] { return keep.done(); });
    if (!keep.done()) throw InputError(name + ": changed while it was read: its cylinders are fewer the second time");
    if (!share.whole())
        for (std::size_t i = first; i < end; ++i) scene.indices.push_back(std::uint32_t(i));
    if (options.report) *options.report = {kWindowBytes + options.chunk_bytes, true};
    return scene;
}

void keep_share(Scene &scene, Share share) {
    if (share.whole()) return;
    const std::size_t n = scene.cylinders.size(), first = share.first(n), end = share.end(n);
    LargeVector<CylinderDesc> kept(scene.cylinders.begin() + std::ptrdiff_t(first),
                                   scene.cylinders.begin() + std::ptrdiff_t(end));
    scene.cylinders = std::move(kept);
    scene.indices.clear();
    for (std::size_t i = first; i < end; ++i) scene.indices.push_back(std::uint32_t(i));
}

Scene parse_settings(std::string_view json_text, const std::string &source) {
    return parse_padded(padded({json_text}), source, false, Role::defaults);
}

void apply_defaults_file(Scene &scene, const std::filesystem::path &path) {
    unsigned seen = 0;
    Scene defaults = parse_padded(read_file(path), path.string(), false, Role::defaults, &seen);
    const auto has = [seen](std::size_t key) { return (seen & (1u << key)) != 0; };
    if (has(kCamera)) {
        scene.camera = defaults.camera;
        scene.has_camera = true;
    }
    if (has(kImage)) scene.image = defaults.image;
    if (has(kBackground)) {
        scene.background = defaults.background;
        scene.transparent = defaults.transparent;
    }
    if (has(kOcclusion)) scene.occlusion = defaults.occlusion;
    if (has(kMaterial)) scene.material = defaults.material;
    if (has(kFog)) scene.fog = defaults.fog;
    if (has(kAmbient)) scene.ambient = defaults.ambient;
    if (has(kLights)) scene.lights = std::move(defaults.lights);
    if (has(kShadows)) scene.shadows = defaults.shadows;
}

void apply_overrides(Scene &scene, const ImageOverrides &overrides) {
    // All or nothing: a rejected flag leaves the scene as it was.
    ImageDesc image = scene.image;
    apply_override("--width", overrides.width, kMaxImageSide, image.width);
    apply_override("--height", overrides.height, kMaxImageSide, image.height);
    apply_override("--spp", overrides.spp, kMaxSpp, image.spp);
    scene.image = image;
}

}  // namespace cylcast
