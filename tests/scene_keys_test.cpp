// The table of scene keys (src/scene/scene_keys.h) against everything that spells
// keys: the loader, the writer, --scene-defaults, the fuzz dictionary and the format's
// documentation. Each check walks the table, so a key added there and forgotten
// elsewhere fails here.
#include "scene/scene_keys.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scene/scene_file.h"
#include "scene/scene_writer.h"
#include "util/error.h"

namespace cylcast {
namespace {

using json = nlohmann::json;
using scene_keys::kObjects;

// Where an object sits in a scene: the path the loader's messages give it, and the
// scene around it.
struct Placement {
    std::string path;
    std::string before, after;
};

const std::map<std::string_view, Placement> kPlacements{
    {"Top level", {"", "{", ", \"cylinders\": []}"}},
    {"camera", {"camera", R"({"cylinders": [], "camera": {)", "}}"}},
    {"image", {"image", R"({"cylinders": [], "image": {)", "}}"}},
    {"lights", {"lights[0]", R"({"cylinders": [], "lights": [{)", "}]}"}},
    {"ambient_occlusion", {"ambient_occlusion", R"({"cylinders": [], "ambient_occlusion": {)", "}}"}},
    {"material", {"material", R"({"cylinders": [], "material": {)", "}}"}},
    {"fog", {"fog", R"({"cylinders": [], "fog": {)", "}}"}},
    {"cylinders", {"cylinders[0]", R"({"cylinders": [{)", "}]}"}},
    {"tubes", {"tubes[0]", R"({"cylinders": [], "tubes": [{)", "}]}"}},
};

// For each object and key, a valid object's members that include the key (with what
// the key needs beside it). The top level's are placed before its "cylinders".
const std::map<std::string_view, std::map<std::string_view, std::string>> kValid{
    {"Top level",
     {{"version", R"("version": 1)"},
      {"camera", R"("camera": {"eye": [0, 0, 5], "target": [0, 0, 0]})"},
      {"image", R"("image": {"width": 8})"},
      {"background", R"("background": "transparent")"},
      {"ambient", R"("ambient": 0.5)"},
      {"lights", R"("lights": [])"},
      {"shadows", R"("shadows": false)"},
      {"cylinders", R"("fog": false)"},  // placed before the "cylinders" every scene has
      {"ambient_occlusion", R"("ambient_occlusion": true)"},
      {"material", R"("material": {})"},
      {"fog", R"("fog": true)"},
      {"tubes", R"("tubes": [])"}}},
    {"camera",
     {{"eye", R"("eye": [0, 0, 5], "target": [0, 0, 0])"},
      {"target", R"("target": [0, 0, 0], "eye": [0, 0, 5])"},
      {"up", R"("eye": [0, 0, 5], "target": [0, 0, 0], "up": [1, 0, 0])"},
      {"fov", R"("eye": [0, 0, 5], "target": [0, 0, 0], "fov": 20)"},
      {"projection", R"("eye": [0, 0, 5], "target": [0, 0, 0], "projection": "orthographic", "height": 2)"},
      {"height", R"("eye": [0, 0, 5], "target": [0, 0, 0], "height": 2, "projection": "orthographic")"}}},
    {"image", {{"width", R"("width": 8)"}, {"height", R"("height": 8)"}, {"spp", R"("spp": 2)"}}},
    {"lights",
     {{"direction", R"("direction": [0, 0, -1])"},
      {"color", R"("direction": [0, 0, -1], "color": [1, 1, 1])"},
      {"space", R"("direction": [0, 0, -1], "space": "camera")"},
      {"position", R"("position": [0, 0, 5])"},
      {"falloff", R"("position": [0, 0, 5], "falloff": "inverse_square")"}}},
    {"ambient_occlusion", {{"samples", R"("samples": 4)"}, {"distance", R"("samples": 4, "distance": 2)"}}},
    {"material", {{"specular", R"("specular": 0.5)"}, {"shininess", R"("shininess": 8)"}}},
    {"fog",
     {{"start", R"("start": 1, "end": 2)"}, {"end", R"("end": 2, "start": 1)"}, {"color", R"("color": [1, 1, 1])"}}},
    {"cylinders",
     {{"base", R"("base": [0, 0, 0], "top": [0, 0, 1], "radius": 1)"},
      {"top", R"("top": [0, 0, 1], "base": [0, 0, 0], "radius": 1)"},
      {"radius", R"("radius": 1, "base": [0, 0, 0], "top": [0, 0, 1])"},
      {"color", R"("base": [0, 0, 0], "top": [0, 0, 1], "radius": 1, "color": [1, 0, 0])"},
      {"radii", R"("base": [0, 0, 0], "top": [0, 0, 1], "radii": [1, 0.5])"},
      {"caps", R"("base": [0, 0, 0], "top": [0, 0, 1], "radius": 1, "caps": false)"},
      {"specular", R"("base": [0, 0, 0], "top": [0, 0, 1], "radius": 1, "specular": 0.5)"},
      {"object", R"("base": [0, 0, 0], "top": [0, 0, 1], "radius": 1, "object": 3)"}}},
    {"tubes",
     {{"points", R"("points": [[0, 0, 0], [0, 0, 1]], "radius": 1)"},
      {"radius", R"("radius": 1, "points": [[0, 0, 0]])"},
      {"radii", R"("points": [[0, 0, 0], [0, 0, 1]], "radii": [1, 0.5])"},
      {"color", R"("points": [[0, 0, 0], [0, 0, 1]], "radius": 1, "color": [1, 0, 0])"},
      {"colors", R"("points": [[0, 0, 0], [0, 0, 1]], "radius": 1, "colors": [[1, 0, 0], [0, 1, 0]])"},
      {"caps", R"("points": [[0, 0, 0], [0, 0, 1]], "radius": 1, "caps": ["flat", "none"])"},
      {"specular", R"("points": [[0, 0, 0], [0, 0, 1]], "radius": 1, "specular": 0.5)"}}},
};

std::string scene_with(std::string_view heading, const std::string &members) {
    const Placement &p = kPlacements.at(heading);
    return p.before + members + p.after;
}

std::string joined(std::span<const std::string_view> keys) {
    std::string text;
    for (std::string_view key : keys) text += (text.empty() ? "" : ", ") + std::string(key);
    return text;
}

std::string read_source_file(const char *relative) {
    std::ifstream in(std::filesystem::path(CYLCAST_SOURCE_DIR) / relative, std::ios::binary);
    EXPECT_TRUE(in) << relative;
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

TEST(SceneKeys, TheTestsKnowEveryObjectAndKeyOfTheTable) {
    EXPECT_EQ(kPlacements.size(), kObjects.size());
    EXPECT_EQ(kValid.size(), kObjects.size());
    for (const scene_keys::Object &object : kObjects) {
        ASSERT_TRUE(kPlacements.contains(object.heading)) << object.heading;
        ASSERT_TRUE(kValid.contains(object.heading)) << object.heading;
        const auto &valid = kValid.at(object.heading);
        EXPECT_EQ(valid.size(), object.keys.size()) << object.heading;
        for (std::string_view key : object.keys) EXPECT_TRUE(valid.contains(key)) << object.heading << "." << key;
    }
}

TEST(SceneKeys, TheLoaderAcceptsEveryKey) {
    for (const scene_keys::Object &object : kObjects) {
        for (std::string_view key : object.keys) {
            const std::string text = scene_with(object.heading, kValid.at(object.heading).at(key));
            EXPECT_NO_THROW(parse_scene(text, "scene.json")) << text;
        }
    }
}

TEST(SceneKeys, AnUnknownKeyIsToldTheTablesKeysInOrder) {
    for (const scene_keys::Object &object : kObjects) {
        const std::string members = kValid.at(object.heading).at(object.keys[0]);
        // Far from every key, so that no "did you mean" comes between (scene_test has those).
        const std::string text = scene_with(object.heading, "\"wavelength\": 1, " + members);
        const std::string &path = kPlacements.at(object.heading).path;
        const std::string expected = "scene.json: " + (path.empty() ? "" : path + ".") +
                                     "wavelength is not a known key (known: " + joined(object.keys) + ")";
        try {
            parse_scene(text, "scene.json");
            ADD_FAILURE() << "accepted: " << text;
        } catch (const InputError &error) {
            EXPECT_EQ(error.what(), expected);
        }
    }
}

// Where each object stands in a written scene.
std::vector<json> objects_in(const json &root, std::string_view heading) {
    if (heading == "Top level") return {root};
    const std::string name = heading == "lights" || heading == "cylinders" ? std::string(heading) : "";
    if (!name.empty()) return root.contains(name) ? std::vector<json>(root[name].begin(), root[name].end()) : std::vector<json>{};
    const std::string key(heading);
    if (!root.contains(key) || !root[key].is_object()) return {};
    return {root[key]};
}

TEST(SceneKeys, TheWriterWritesOnlyKeysOfTheTable) {
    // Every key the writer may write, over two scenes: the two projections, both kinds of light.
    const char *const scenes[] = {
        R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [1, 1, 0], "projection": "orthographic", "height": 3},
            "image": {"width": 8, "height": 6, "spp": 2}, "background": [0.5, 0.5, 0.5], "ambient": 0.3, "shadows": false,
            "ambient_occlusion": {"samples": 4, "distance": 2}, "material": {"specular": 0.5, "shininess": 8},
            "fog": {"start": 1, "end": 9, "color": [1, 1, 1]},
            "lights": [{"position": [0, 0, 5], "falloff": "inverse_square", "color": [1, 0, 0], "space": "camera"},
                       {"direction": [0, 0, -1]}],
            "cylinders": [{"base": [0, 0, 0], "top": [0, 0, 1], "radius": 1, "color": [1, 0, 0], "caps": false, "specular": 0.25}]})",
        R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 20}, "background": "transparent", "fog": true,
            "lights": [{"direction": [0, 0, -1], "space": "camera"}], "cylinders": []})",
    };
    std::map<std::string_view, std::set<std::string>> written;
    for (const char *text : scenes) {
        const std::string out = scene_json(parse_scene(text, "scene.json"));
        const json root = json::parse(out);
        for (const scene_keys::Object &object : kObjects) {
            for (const json &value : objects_in(root, object.heading)) {
                ASSERT_TRUE(value.is_object()) << out;
                for (const auto &[key, member] : value.items()) {
                    EXPECT_NE(std::find(object.keys.begin(), object.keys.end(), key), object.keys.end())
                        << object.heading << ": " << key << " in " << out;
                    written[object.heading].insert(key);
                }
            }
        }
    }
    // The walk saw the writer's output: every object, and the keys that are written
    // always. Tubes are written as the cylinders they are made of.
    EXPECT_EQ(written.size(), kObjects.size() - 1);
    EXPECT_FALSE(written.contains("tubes"));
    EXPECT_EQ(written["Top level"].size(), kObjects[0].keys.size() - 1);
    EXPECT_FALSE(written["Top level"].contains("tubes"));
    EXPECT_EQ(written["camera"], (std::set<std::string>{"eye", "target", "up", "fov", "projection", "height"}));
}

// Values of every top-level key for --scene-defaults: those of a scene to start from,
// then others that must replace them.
const std::map<std::string_view, std::pair<const char *, const char *>> kSettings{
    {"camera", {R"({"eye": [0, 0, 5], "target": [0, 0, 0]})", R"({"eye": [0, 5, 0], "target": [0, 0, 0], "up": [1, 0, 0]})"}},
    {"image", {R"({"width": 8, "height": 6})", R"({"spp": 3})"}},
    {"background", {"[0.5, 0.5, 0.5]", R"("transparent")"}},
    {"ambient", {"0.3", "0.7"}},
    {"lights", {R"([{"direction": [0, 0, -1]}, {"direction": [0, -1, 0]}])", R"([{"position": [1, 2, 3]}])"}},
    {"shadows", {"false", "true"}},
    {"ambient_occlusion", {R"({"samples": 4, "distance": 2})", R"({"samples": 2})"}},
    {"material", {R"({"specular": 0.5})", R"({"shininess": 8})"}},
    {"fog", {R"({"start": 1, "end": 9})", R"({"color": [1, 0, 0]})"}},
};

std::string settings(const std::map<std::string_view, std::string> &values) {
    std::string text = "{";
    for (const auto &[key, value] : values) text += (text.size() > 1 ? ", \"" : "\"") + std::string(key) + "\": " + value;
    return text + "}";
}

class DefaultsFile : public ::testing::Test {
protected:
    void SetUp() override {
        path_ = std::filesystem::temp_directory_path() / ("scene_keys_test_" + std::to_string(::getpid()) + ".json");
    }
    void TearDown() override { std::filesystem::remove(path_); }

    Scene applied(const Scene &scene, const std::string &text) const {
        std::ofstream(path_) << text;
        Scene result = scene;
        apply_defaults_file(result, path_);
        return result;
    }

    std::filesystem::path path_;
};

TEST_F(DefaultsFile, ReplacesEveryTopLevelKeyButGeometryAndVersion) {
    std::map<std::string_view, std::string> firsts;
    for (const auto &[key, values] : kSettings) firsts[key] = values.first;
    const Scene start = parse_settings(settings(firsts), "first.json");
    for (std::string_view key : scene_keys::kScene) {
        if (key == "cylinders" || key == "tubes" || key == "version") {
            EXPECT_FALSE(kSettings.contains(key)) << key;
            continue;
        }
        ASSERT_TRUE(kSettings.contains(key)) << key;
        const Scene after = applied(start, settings({{key, kSettings.at(key).second}}));
        std::map<std::string_view, std::string> expected_values = firsts;
        expected_values[key] = kSettings.at(key).second;
        const Scene expected = parse_settings(settings(expected_values), "expected.json");
        EXPECT_NE(scene_json(after), scene_json(start)) << key;
        EXPECT_EQ(scene_json(after), scene_json(expected)) << key;
    }
    EXPECT_EQ(scene_json(applied(start, R"({"version": 1})")), scene_json(start));
    try {
        applied(start, R"({"cylinders": []})");
        ADD_FAILURE() << "a defaults file with cylinders was accepted";
    } catch (const InputError &error) {
        EXPECT_EQ(error.what(), path_.string() + ": cylinders must not be in a defaults file, which holds no geometry, got []");
    }
    try {
        applied(start, R"({"tubes": []})");
        ADD_FAILURE() << "a defaults file with tubes was accepted";
    } catch (const InputError &error) {
        EXPECT_EQ(error.what(), path_.string() + ": tubes must not be in a defaults file, which holds no geometry, got []");
    }
}

// The string values, each with a scene that holds it at `%`.
struct Choice {
    std::span<const std::string_view> values;
    std::string scene;
};
const Choice kChoices[] = {
    {scene_keys::kProjections,
     R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "height": 2, "projection": %}, "cylinders": []})"},
    {scene_keys::kLightSpaces, R"({"lights": [{"direction": [0, 0, -1], "space": %}], "cylinders": []})"},
    {scene_keys::kFalloffs, R"({"lights": [{"position": [0, 0, 5], "falloff": %}], "cylinders": []})"},
    {std::span<const std::string_view>(&scene_keys::kTransparent, 1), R"({"background": %, "cylinders": []})"},
};

std::string holding(const Choice &choice, std::string_view value) {
    std::string quoted = "\"";  // appended, not "\"" + ...: gcc 12 warns of an overlap that is none
    quoted.append(value).append("\"");
    std::string text = choice.scene;
    return text.replace(text.find('%'), 1, quoted);
}

// Each value is read and written back as itself; the first, the default, is not written.
TEST(SceneKeys, EveryStringValueIsReadAndWrittenBack) {
    for (const Choice &choice : kChoices) {
        for (std::size_t k = 0; k < choice.values.size(); ++k) {
            std::string text = holding(choice, choice.values[k]);
            if (choice.values[k] == "perspective") text.erase(text.find(R"("height": 2, )"), 13);
            const std::string written = scene_json(parse_scene(text, "scene.json"));
            const bool is_written = written.find(holding({{}, "%"}, choice.values[k])) != std::string::npos;
            EXPECT_EQ(is_written, k > 0 || choice.values.size() == 1) << text << " -> " << written;
            EXPECT_EQ(scene_json(parse_scene(written, "written.json")), written);
        }
    }
    // The positions stand for scene.h's values.
    EXPECT_EQ(parse_scene(holding(kChoices[0], "orthographic"), "s").camera.projection, Projection::orthographic);
    EXPECT_EQ(parse_scene(holding(kChoices[1], "camera"), "s").lights[0].space, LightSpace::camera);
    EXPECT_EQ(parse_scene(holding(kChoices[2], "inverse_square"), "s").lights[0].falloff, Falloff::inverse_square);
    EXPECT_TRUE(parse_scene(holding(kChoices[3], "transparent"), "s").transparent);
}

TEST(SceneKeys, TheFuzzDictionaryHoldsEveryKeyAndStringValue) {
    const std::string dict = read_source_file("tests/fuzz/scene.dict");
    std::set<std::string> lines;
    std::istringstream in(dict);
    for (std::string line; std::getline(in, line);) lines.insert(line);
    const auto entry = [](std::string_view word) { return "\"\\\"" + std::string(word) + "\\\"\""; };
    for (const scene_keys::Object &object : kObjects)
        for (std::string_view key : object.keys) EXPECT_TRUE(lines.contains(entry(key))) << object.heading << "." << key;
    for (const Choice &choice : kChoices)
        for (std::string_view value : choice.values) EXPECT_TRUE(lines.contains(entry(value))) << value;
}

// Each object's section of docs/scene-format.md has a table whose rows are its keys.
TEST(SceneKeys, TheFormatsDocumentationTablesEveryKeyInItsSection) {
    const std::string docs = read_source_file("docs/scene-format.md");
    for (const scene_keys::Object &object : kObjects) {
        const std::size_t begin = docs.find("\n### " + std::string(object.heading) + "\n");
        ASSERT_NE(begin, std::string::npos) << object.heading;
        const std::size_t end = docs.find("\n#", begin + 1);
        const std::string section = docs.substr(begin, end - begin);
        std::set<std::string> rows;
        for (std::size_t at = section.find("\n| `"); at != std::string::npos; at = section.find("\n| `", at + 1)) {
            const std::size_t name = at + 4;
            rows.insert(section.substr(name, section.find('`', name) - name));
        }
        EXPECT_EQ(rows, std::set<std::string>(object.keys.begin(), object.keys.end())) << object.heading;
    }
}

}  // namespace
}  // namespace cylcast
