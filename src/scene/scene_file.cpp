#include "scene/scene_file.h"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "util/error.h"

namespace cylcast {
namespace {

using json = nlohmann::json;

// Cuts at a character boundary so a shortened message is still valid UTF-8.
std::string abbreviate(std::string text, std::size_t max_size) {
    if (text.size() <= max_size) return text;
    std::size_t cut = max_size - 3;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
    text.resize(cut);
    return text + "...";
}

bool nests_within(const json &value, int levels) {
    if (!value.is_structured()) return true;
    if (levels == 0) return false;
    return std::all_of(value.begin(), value.end(),
                       [&](const json &element) { return nests_within(element, levels - 1); });
}

// Bounded, so a hostile file can neither flood the message nor make dump() recurse
// through thousands of nested arrays.
std::string show(const json &value) {
    if (!nests_within(value, 8)) return value.is_array() ? "[...]" : "{...}";
    return abbreviate(value.dump(), 80);
}

// Keys from the file may hold anything, a newline included; quoting keeps the
// message on one line and unambiguous.
std::string join(const std::string &path, const std::string &key) {
    const bool plain = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    });
    const std::string name = plain ? key : show(json(key));
    return path.empty() ? name : path + "." + name;
}

std::string display(const std::string &path) { return path.empty() ? "top level" : path; }

std::string range_problem(int lo, int hi) {
    return lo == hi ? "must be " + std::to_string(lo)
                    : "must be in " + std::to_string(lo) + ".." + std::to_string(hi);
}

// nlohmann keeps just one of two equal keys, silently, so the parser callback checks
// every object's keys itself. It tracks where the parser is to name the offender.
class ParseTracker {
public:
    explicit ParseTracker(const std::string &source) : source_(source) {}

    // The path of the value the parser is reading now. Built only on demand: building
    // it at every level would cost time quadratic in the nesting depth.
    std::string current_path() const {
        std::string path;
        for (const Level &level : levels_)
            path = level.is_array ? path + "[" + std::to_string(level.elements) + "]" : join(path, level.key);
        return path;
    }

    bool on_event(json::parse_event_t event, const json &parsed) {
        switch (event) {
        case json::parse_event_t::object_start:
        case json::parse_event_t::array_start:
            levels_.emplace_back(event == json::parse_event_t::array_start);
            break;
        case json::parse_event_t::object_end:
        case json::parse_event_t::array_end:
            levels_.pop_back();
            count_element();
            break;
        case json::parse_event_t::key:
            add_key(parsed.get<std::string>());
            break;
        case json::parse_event_t::value:
            count_element();
            break;
        }
        return true;
    }

private:
    struct Level {
        explicit Level(bool array) : is_array(array) {}
        bool is_array;
        std::size_t elements = 0;  // finished so far: the index of the one being read
        std::string key;           // the latest, in an object
        std::set<std::string> keys;
    };

    void count_element() {
        if (!levels_.empty()) ++levels_.back().elements;
    }

    void add_key(const std::string &key) {
        Level &top = levels_.back();
        top.key = key;
        if (!top.keys.insert(key).second) throw InputError(source_ + ": " + current_path() + " appears twice");
    }

    const std::string &source_;
    std::vector<Level> levels_;
};

// nlohmann says "[json.exception.parse_error.101] parse error at line 3, column 5: <detail>";
// the id means nothing to the user, and the position reads better last.
std::string describe(const json::parse_error &error) {
    const std::string what = error.what();
    const std::size_t at = what.find(" at line ");
    const std::size_t colon = at == std::string::npos ? at : what.find(": ", at);
    if (colon == std::string::npos) return abbreviate(what, 200);
    const std::string position = what.substr(at + 4, colon - at - 4);
    return abbreviate(what.substr(colon + 2), 200) + " (" + position + ")";
}

// In nlohmann's own words: line counted from 1, column the offset past the last newline.
std::string position_of(std::string_view text, std::size_t offset) {
    const std::string_view before = text.substr(0, offset);
    const std::size_t newline = before.rfind('\n');
    const std::size_t column = newline == std::string_view::npos ? offset + 1 : offset - newline;
    return "line " + std::to_string(std::count(before.begin(), before.end(), '\n') + 1) + ", column " +
           std::to_string(column);
}

json parse_json(std::string_view text, const std::string &source) {
    // nlohmann takes a NUL byte for the end of input and would ignore what follows it.
    if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos)
        throw InputError(source + ": invalid JSON: NUL byte (" + position_of(text, nul) + ")");
    ParseTracker tracker(source);
    const json::parser_callback_t callback = [&tracker](int, json::parse_event_t event, json &parsed) {
        return tracker.on_event(event, parsed);
    };
    try {
        return json::parse(text.begin(), text.end(), callback, true);
    } catch (const json::parse_error &error) {
        throw InputError(source + ": invalid JSON: " + describe(error));
    } catch (const json::out_of_range &error) {
        // The parser's one out_of_range: "number overflow parsing '1e400'", a literal
        // beyond a double. It names no position, but the tracker knows the field.
        const std::string what = error.what();
        const std::size_t open = what.find('\''), close = what.rfind('\'');
        const std::string literal = open < close ? what.substr(open + 1, close - open - 1) : "an overflowing number";
        throw InputError(source + ": " + display(tracker.current_path()) + " must be within float range, got " +
                         abbreviate(literal, 80));
    }
}

// One value of the document with its path, so every check can name what it rejects.
class Field {
public:
    Field(const std::string &source, std::string path, const json &value)
        : source_(&source), path_(std::move(path)), value_(&value) {}

    [[noreturn]] void fail(const std::string &problem, const std::string &got) const {
        throw InputError(*source_ + ": " + display(path_) + " " + problem + ", got " + got);
    }
    [[noreturn]] void fail(const std::string &problem) const { fail(problem, show(*value_)); }

    // Checks the type first: a key list means nothing on a number.
    void expect_object(std::initializer_list<std::string> known) const {
        if (!value_->is_object()) fail("must be an object");
        for (const auto &item : value_->items()) {
            const std::string &key = item.key();
            if (std::find(known.begin(), known.end(), key) != known.end()) continue;
            std::string list;
            for (const std::string &name : known) list += (list.empty() ? "" : ", ") + name;
            throw InputError(*source_ + ": " + join(path_, key) + " is not a known key (known: " + list + ")");
        }
    }

    std::optional<Field> find(const std::string &key) const {
        const auto it = value_->find(key);
        if (it == value_->end()) return std::nullopt;
        return Field(*source_, join(path_, key), *it);
    }

    Field at(const std::string &key) const {
        if (auto field = find(key)) return *field;
        throw InputError(*source_ + ": " + join(path_, key) + " is missing");
    }

    // A default stands in as if the file had said it, so it gets the same checks.
    Field at_or(const std::string &key, const json &fallback) const {
        return find(key).value_or(Field(*source_, join(path_, key), fallback));
    }

    std::size_t array_size() const {
        if (!value_->is_array()) fail("must be an array");
        return value_->size();
    }

    std::vector<Field> elements() const {
        std::vector<Field> result;
        for (std::size_t i = 0; i < array_size(); ++i)
            result.emplace_back(*source_, path_ + "[" + std::to_string(i) + "]", (*value_)[i]);
        return result;
    }

    float number() const {
        if (!value_->is_number()) fail("must be a number");
        const double x = value_->get<double>();
        if (!(std::abs(x) <= FLT_MAX)) fail("must be within float range");
        return static_cast<float>(x);
    }

    float coordinate() const {
        static_assert(kMaxCoordinate == 1e9, "the message below states the limit");
        const float x = number();
        if (std::abs(x) > kMaxCoordinate) fail("must be between -1e9 and 1e9");
        return x;
    }

    float non_negative() const {
        const float x = number();
        if (x < 0) fail("must be >= 0");
        return x;
    }

    float color_component() const {
        static_assert(kMaxColor == 1e6, "the message below states the limit");
        const float x = non_negative();
        if (x > kMaxColor) fail("must be <= 1e6");
        return x;
    }

    float positive_coordinate() const {
        const float x = coordinate();
        // Checked after rounding: 1e-50 is positive but becomes a float zero.
        if (!(x > 0)) fail("must be > 0");
        return x;
    }

    int integer(int lo, int hi) const {
        if (!value_->is_number_integer()) fail("must be an integer");
        // Compared before narrowing, so a huge literal cannot wrap into range.
        const bool in_range =
            value_->is_number_unsigned()
                ? std::cmp_greater_equal(value_->get<std::uint64_t>(), lo) &&
                      std::cmp_less_equal(value_->get<std::uint64_t>(), hi)
                : value_->get<std::int64_t>() >= lo && value_->get<std::int64_t>() <= hi;
        if (!in_range) fail(range_problem(lo, hi));
        return value_->get<int>();
    }

    bool boolean() const {
        if (!value_->is_boolean()) fail("must be true or false");
        return value_->get<bool>();
    }

    glm::vec3 vec3(float (Field::*component)() const = &Field::number) const {
        if (!value_->is_array() || value_->size() != 3) fail("must be an array of 3 numbers");
        const std::vector<Field> parts = elements();
        return {(parts[0].*component)(), (parts[1].*component)(), (parts[2].*component)()};
    }

private:
    const std::string *source_;
    std::string path_;
    const json *value_;
};

bool parallel(glm::dvec3 a, glm::dvec3 b) {
    return glm::length(glm::cross(glm::normalize(a), glm::normalize(b))) < 1e-6;
}

CameraDesc read_camera(const Field &field) {
    field.expect_object({"eye", "target", "up", "fov"});
    CameraDesc camera;
    camera.eye = field.at("eye").vec3(&Field::coordinate);
    const Field target = field.at("target");
    camera.target = target.vec3(&Field::coordinate);
    if (camera.target == camera.eye) target.fail("must differ from camera.eye");

    static const json default_up = {0, 1, 0};
    const Field up = field.at_or("up", default_up);
    camera.up = up.vec3();
    if (camera.up == glm::vec3(0)) up.fail("must not be the zero vector");
    if (parallel(glm::dvec3(camera.up), glm::dvec3(camera.target) - glm::dvec3(camera.eye)))
        up.fail("must not be parallel to the view direction (target - eye)");

    if (auto fov = field.find("fov")) {
        camera.fov_degrees = fov->number();
        if (!(camera.fov_degrees > 0 && camera.fov_degrees < 180)) fov->fail("must be > 0 and < 180");
    }
    return camera;
}

ImageDesc read_image(const Field &field) {
    field.expect_object({"width", "height", "spp"});
    ImageDesc image;
    if (auto width = field.find("width")) image.width = width->integer(1, kMaxImageSide);
    if (auto height = field.find("height")) image.height = height->integer(1, kMaxImageSide);
    if (auto spp = field.find("spp")) image.spp = spp->integer(1, kMaxSpp);
    return image;
}

LightDesc read_light(const Field &field) {
    field.expect_object({"direction", "color"});
    LightDesc light;
    const Field direction = field.at("direction");
    light.direction = direction.vec3();
    if (light.direction == glm::vec3(0)) direction.fail("must not be the zero vector");
    if (auto color = field.find("color")) light.color = color->vec3(&Field::color_component);
    return light;
}

CylinderDesc read_cylinder(const Field &field) {
    field.expect_object({"base", "top", "radius", "color", "caps"});
    CylinderDesc cylinder;
    cylinder.base = field.at("base").vec3(&Field::coordinate);
    const Field top = field.at("top");
    cylinder.top = top.vec3(&Field::coordinate);
    if (cylinder.top == cylinder.base) top.fail("must differ from base");
    cylinder.radius = field.at("radius").positive_coordinate();
    if (auto color = field.find("color")) cylinder.color = color->vec3(&Field::color_component);
    if (auto caps = field.find("caps")) cylinder.caps = caps->boolean();
    return cylinder;
}

// Checked before the elements, so an oversized file fails fast.
void check_count(const Field &field, std::size_t limit) {
    const std::size_t count = field.array_size();
    if (count > limit) field.fail("must have at most " + std::to_string(limit) + " entries", std::to_string(count));
}

std::vector<LightDesc> read_lights(const Field &field) {
    check_count(field, kMaxLights);
    std::vector<LightDesc> lights;
    for (const Field &element : field.elements()) lights.push_back(read_light(element));
    return lights;
}

std::vector<CylinderDesc> read_cylinders(const Field &field) {
    check_count(field, kMaxCylinders);
    std::vector<CylinderDesc> cylinders;
    for (const Field &element : field.elements()) cylinders.push_back(read_cylinder(element));
    return cylinders;
}

// std::FILE rather than a stream: fopen and fread leave errno to say why they failed.
std::string read_file(const std::filesystem::path &path) {
    const auto failure = [&](const char *what) {
        const std::string reason = std::generic_category().message(errno);
        return InputError(path.string() + ": cannot " + what + ": " + reason);
    };
    const std::unique_ptr<std::FILE, int (*)(std::FILE *)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!file) throw failure("open");
    std::string text;
    char buffer[1 << 16];
    std::size_t count;
    while ((count = std::fread(buffer, 1, sizeof buffer, file.get())) > 0) text.append(buffer, count);
    // A directory opens fine on Linux; the first read is what fails, with EISDIR.
    if (std::ferror(file.get())) throw failure("read");
    return text;
}

void apply_override(const char *flag, std::optional<int> value, int hi, int &target) {
    if (!value) return;
    if (*value < 1 || *value > hi)
        throw InputError(std::string(flag) + " " + range_problem(1, hi) + ", got " + std::to_string(*value));
    target = *value;
}

}  // namespace

Scene parse_scene(std::string_view json_text, const std::string &source) {
    const json document = parse_json(json_text, source);
    const Field root(source, "", document);
    root.expect_object({"version", "camera", "image", "background", "ambient", "lights", "shadows", "cylinders"});
    // Only a check: version 1 is the one format there is.
    if (auto version = root.find("version")) version->integer(1, 1);

    Scene scene;
    scene.camera = read_camera(root.at("camera"));
    if (auto image = root.find("image")) scene.image = read_image(*image);
    if (auto background = root.find("background")) scene.background = background->vec3(&Field::color_component);
    if (auto ambient = root.find("ambient")) scene.ambient = ambient->color_component();
    if (auto lights = root.find("lights")) scene.lights = read_lights(*lights);
    if (auto shadows = root.find("shadows")) scene.shadows = shadows->boolean();
    scene.cylinders = read_cylinders(root.at("cylinders"));
    return scene;
}

Scene load_scene(const std::filesystem::path &path) { return parse_scene(read_file(path), path.string()); }

void apply_overrides(Scene &scene, const ImageOverrides &overrides) {
    // All or nothing: a rejected flag leaves the scene as it was.
    ImageDesc image = scene.image;
    apply_override("--width", overrides.width, kMaxImageSide, image.width);
    apply_override("--height", overrides.height, kMaxImageSide, image.height);
    apply_override("--spp", overrides.spp, kMaxSpp, image.spp);
    scene.image = image;
}

}  // namespace cylcast
