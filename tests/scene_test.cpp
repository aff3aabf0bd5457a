#include "scene/scene_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "render/frame_setup.h"
#include "scene/scene_writer.h"
#include "scene/tubes.h"
#include "util/error.h"
#include "bytes_read.h"

namespace cylcast {
namespace {

using json = nlohmann::json;

// Every field set, none to its default, so a parse that ignores a key shows.
const char *const kFullScene = R"({
  "version": 1,
  "camera": {"eye": [0, 2, 10], "target": [0, 0.5, 0], "up": [0, 1, 0.25], "fov": 30},
  "image": {"width": 320, "height": 200, "spp": 4},
  "background": [0.1, 0.2, 0.3],
  "ambient": 0.25,
  "lights": [{"direction": [-1, -2, -3], "color": [1, 0.5, 0.25]},
             {"direction": [0, -1, 0], "color": [0, 0, 2]}],
  "shadows": false,
  "cylinders": [
    {"base": [0, 0, 0], "top": [0, 1, 0], "radius": 0.5, "color": [0.8, 0.2, 0.2], "caps": false},
    {"base": [1, 2, 3], "top": [4, 5, 6], "radius": 2, "color": [0, 0.5, 1], "caps": true}
  ]
})";

// The message of the InputError that parsing `text` throws; a test failure if none.
std::string error_for(std::string_view text) {
    try {
        parse_scene(text, "scene.json");
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError for: " << text;
    return "";
}

std::string error_for_overrides(const ImageOverrides &overrides) {
    Scene scene;
    try {
        apply_overrides(scene, overrides);
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError";
    return "";
}

void expect_vec3(glm::vec3 actual, float x, float y, float z) {
    EXPECT_EQ(actual.x, x);
    EXPECT_EQ(actual.y, y);
    EXPECT_EQ(actual.z, z);
}

void expect_same(const Scene &a, const Scene &b) {
    EXPECT_EQ(a.camera.eye, b.camera.eye);
    EXPECT_EQ(a.camera.target, b.camera.target);
    EXPECT_EQ(a.camera.up, b.camera.up);
    EXPECT_EQ(a.camera.fov_degrees, b.camera.fov_degrees);
    EXPECT_EQ(a.image.width, b.image.width);
    EXPECT_EQ(a.image.height, b.image.height);
    EXPECT_EQ(a.image.spp, b.image.spp);
    EXPECT_EQ(a.background, b.background);
    EXPECT_EQ(a.ambient, b.ambient);
    EXPECT_EQ(a.shadows, b.shadows);
    ASSERT_EQ(a.lights.size(), b.lights.size());
    for (std::size_t i = 0; i < a.lights.size(); ++i) {
        EXPECT_EQ(a.lights[i].direction, b.lights[i].direction);
        EXPECT_EQ(a.lights[i].color, b.lights[i].color);
    }
    ASSERT_EQ(a.cylinders.size(), b.cylinders.size());
    for (std::size_t i = 0; i < a.cylinders.size(); ++i) {
        EXPECT_EQ(a.cylinders[i].base, b.cylinders[i].base);
        EXPECT_EQ(a.cylinders[i].top, b.cylinders[i].top);
        EXPECT_EQ(a.cylinders[i].radius, b.cylinders[i].radius);
        EXPECT_EQ(a.cylinders[i].color, b.cylinders[i].color);
        EXPECT_EQ(a.cylinders[i].ends, b.cylinders[i].ends);
        EXPECT_EQ(a.cylinders[i].top_radius, b.cylinders[i].top_radius);
        EXPECT_EQ(a.cylinders[i].specular, b.cylinders[i].specular);
        EXPECT_EQ(a.cylinders[i].object, b.cylinders[i].object);
    }
}


// A scene of `count` cylinders whose array comes first, in the middle or last among the
// root's keys, written out compactly or spread over lines, with now and then an escaped
// key and a record of its own shape: the chunked reading gets cuts of every kind to make.
std::string large_scene(int count, int place, bool compact) {
    const char *gap = compact ? "" : "\n   ";
    std::string records;
    for (int i = 0; i < count; ++i) {
        if (i) records += compact ? "," : ",\n  ";
        const std::string v = std::to_string(i % 97) + "." + std::to_string(i % 13);
        if (i % 11 == 5) {
            records.append(R"({"ba\u0073e":[)").append(v).append(R"(,0,1],"top":[0,)").append(v).append(
                R"(,2],"radius":0.25})");
        } else {
            records.append("{").append(gap).append(R"("base": [)").append(v).append(", 1e-3, -").append(v);
            records.append(R"(], "top": [1, )").append(v).append(R"(, 2.5E1], "radius": )");
            records.append(std::to_string(0.01 + i % 7)).append(R"(, "color": [0.5, 0.25, 1],)").append(gap);
            records.append(R"( "caps": )").append(i % 3 ? "true" : "false").append("}");
        }
    }
    const std::string cylinders = R"("cylinders": [)" + records + (compact ? "]" : "\n ]");
    const std::string camera = R"("camera": {"eye": [0, 0, 30], "target": [0, 0, 0]})";
    const std::string lights = R"("lights": [{"direction": [-1, -2, -1]}])";
    const std::string sep = compact ? "," : ",\n ";
    if (place == 0) return "{" + cylinders + sep + camera + sep + lights + "}";
    if (place == 1) return "{" + camera + sep + cylinders + sep + lights + "}";
    return "{" + camera + sep + lights + sep + cylinders + (compact ? "}" : "\n}\n");
}

const ParseOptions kWhole{.threads = 1, .chunk_bytes = SIZE_MAX};

TEST(SceneFile, ChunkedReadingGivesTheSameScene) {
    for (int place = 0; place < 3; ++place) {
        for (bool compact : {true, false}) {
            const std::string text = large_scene(3000, place, compact);
            const Scene whole = parse_scene(text, "scene.json", kWhole);
            ASSERT_EQ(whole.cylinders.size(), 3000u);
            for (std::size_t chunk : {1, 37, 500, 20000}) {
                for (unsigned threads : {1u, 3u}) {
                    SCOPED_TRACE("place " + std::to_string(place) + ", chunk " + std::to_string(chunk) + ", threads " +
                                 std::to_string(threads) + (compact ? ", compact" : ""));
                    expect_same(parse_scene(text, "scene.json", {.threads = threads, .chunk_bytes = chunk}), whole);
                }
            }
        }
    }
}

// Whatever is wrong, and wherever, the message is the one the whole file gives.
TEST(SceneFile, ChunkedReadingReportsWhatTheWholeFileReports) {
    const std::string text = large_scene(2000, 2, false);
    const auto record = [&](int k) { return text.find(R"("base": [)" + std::to_string(k % 97) + "." + std::to_string(k % 13) + ",", text.find("\"cylinders\"")); };
    std::vector<std::string> broken;
    auto edit = [&](std::size_t at, std::size_t erase, const std::string &insert) {
        std::string t = text;
        broken.push_back(t.replace(at, erase, insert));
    };
    edit(record(1500), 0, R"("radius": -1, )");                       // a bad value, and a duplicate key
    edit(record(700), 0, R"("colour": [1, 1, 1], )");                  // an unknown key
    edit(text.rfind(']'), 0, ",");                                      // a trailing comma
    edit(text.find("},", record(900)) + 1, 1, "");                      // a missing comma between records
    edit(text.find("},", record(901)) + 1, 0, " {\"base\": [0,0,0]}, ");  // a record with keys missing
    edit(record(1200), 0, std::string("\0", 1));                        // a NUL byte
    edit(record(300), 0, R"("}, {": 1, )");                             // a key that looks like a cut
    edit(text.rfind('}'), 0, R"(, "cylinders": [])");                  // the array twice
    edit(record(1999), 0, R"("base": [0, 0, 1e39], )");                // beyond float
    for (const std::string &t : broken) {
        std::string expected;
        try {
            parse_scene(t, "scene.json", kWhole);
        } catch (const InputError &e) {
            expected = e.what();
        }
        ASSERT_FALSE(expected.empty()) << "the edit left a valid scene";
        for (std::size_t chunk : {1, 64, 4096}) {
            try {
                parse_scene(t, "scene.json", {.threads = 2, .chunk_bytes = chunk});
                ADD_FAILURE() << "accepted in chunks of " << chunk << ": " << expected;
            } catch (const InputError &e) {
                EXPECT_EQ(e.what(), expected) << "chunks of " << chunk;
            }
        }
    }
}
// --- Valid scenes -------------------------------------------------------------------

TEST(ParseScene, ReadsEveryField) {
    const Scene scene = parse_scene(kFullScene, "scene.json");
    expect_vec3(scene.camera.eye, 0, 2, 10);
    expect_vec3(scene.camera.target, 0, 0.5f, 0);
    expect_vec3(scene.camera.up, 0, 1, 0.25f);
    EXPECT_EQ(scene.camera.fov_degrees, 30);
    EXPECT_EQ(scene.image.width, 320);
    EXPECT_EQ(scene.image.height, 200);
    EXPECT_EQ(scene.image.spp, 4);
    expect_vec3(scene.background, 0.1f, 0.2f, 0.3f);
    EXPECT_EQ(scene.ambient, 0.25f);
    EXPECT_FALSE(scene.shadows);
    ASSERT_EQ(scene.lights.size(), 2u);
    expect_vec3(scene.lights[0].direction, -1, -2, -3);
    expect_vec3(scene.lights[0].color, 1, 0.5f, 0.25f);
    expect_vec3(scene.lights[1].direction, 0, -1, 0);
    expect_vec3(scene.lights[1].color, 0, 0, 2);
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_vec3(scene.cylinders[0].base, 0, 0, 0);
    expect_vec3(scene.cylinders[0].top, 0, 1, 0);
    EXPECT_EQ(scene.cylinders[0].radius, 0.5f);
    expect_vec3(scene.cylinders[0].color, 0.8f, 0.2f, 0.2f);
    EXPECT_EQ(scene.cylinders[0].ends, kOpen);
    expect_vec3(scene.cylinders[1].base, 1, 2, 3);
    expect_vec3(scene.cylinders[1].top, 4, 5, 6);
    EXPECT_EQ(scene.cylinders[1].radius, 2);
    expect_vec3(scene.cylinders[1].color, 0, 0.5f, 1);
    EXPECT_EQ(scene.cylinders[1].ends, kCapped);
}

TEST(ParseScene, AppliesDefaults) {
    const Scene scene = parse_scene(R"({"camera": {"eye": [1, 2, 3], "target": [0, 0, 0]},
        "lights": [{"direction": [0, 0, -1]}],
        "image": {"height": 100},
        "cylinders": [{"base": [0, 0, 0], "top": [0, 0, 1], "radius": 3}]})",
                                    "scene.json");
    expect_vec3(scene.camera.up, 0, 1, 0);
    EXPECT_EQ(scene.camera.fov_degrees, 45);
    EXPECT_EQ(scene.image.width, 640);
    EXPECT_EQ(scene.image.height, 100);
    EXPECT_EQ(scene.image.spp, 1);
    expect_vec3(scene.background, 0, 0, 0);
    EXPECT_EQ(scene.ambient, 0.1f);
    EXPECT_TRUE(scene.shadows);
    ASSERT_EQ(scene.lights.size(), 1u);
    expect_vec3(scene.lights[0].color, 1, 1, 1);
    ASSERT_EQ(scene.cylinders.size(), 1u);
    expect_vec3(scene.cylinders[0].color, 0.8f, 0.8f, 0.8f);
    EXPECT_EQ(scene.cylinders[0].ends, kCapped);
}

TEST(ParseScene, NoLightsAndNoCylindersAreFine) {
    const Scene scene = parse_scene(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": []})",
                                    "scene.json");
    EXPECT_TRUE(scene.cylinders.empty());
    EXPECT_TRUE(scene.lights.empty());
}

TEST(ParseScene, WhitespaceAndKeyOrderDoNotMatter) {
    const json compact = json::parse(kFullScene);
    const std::string spread = "\r\n\t " + compact.dump(7, '\t') + " \n\n";
    // nlohmann keeps keys sorted; writing them in reverse order exercises the parser.
    std::string reversed = "{";
    for (auto it = compact.rbegin(); it != compact.rend(); ++it)
    {
        // Appended piece by piece: gcc 12 warns of an overlap (-Wrestrict) in "," + string that is none.
        if (reversed.size() > 1) reversed += ',';
        reversed += json(it.key()).dump();
        reversed += ':';
        reversed += it.value().dump();
    }
    reversed += "}";
    const Scene expected = parse_scene(kFullScene, "scene.json");
    expect_same(parse_scene(spread, "scene.json"), expected);
    expect_same(parse_scene(reversed, "scene.json"), expected);
}

TEST(ParseScene, AcceptsValuesAtTheLimits) {
    const Scene scene = parse_scene(R"({"version": 1,
        "camera": {"eye": [1e9, -1e9, 0], "target": [0, 0, 0], "up": [0, 0, 1], "fov": 179.5},
        "image": {"width": 16384, "height": 1, "spp": 4096},
        "background": [0, 0, 1e6], "ambient": 0,
        "cylinders": [{"base": [-1e9, 0, 0], "top": [1e9, 0, 0], "radius": 1e9, "color": [0, 0, 0]},
                      {"base": [0, 0, 0], "top": [0, 0, 1e-30], "radius": 1e-30}]})",
                                    "scene.json");
    expect_vec3(scene.camera.eye, 1e9f, -1e9f, 0);
    EXPECT_EQ(scene.camera.fov_degrees, 179.5f);
    EXPECT_EQ(scene.image.width, kMaxImageSide);
    EXPECT_EQ(scene.image.height, 1);
    EXPECT_EQ(scene.image.spp, kMaxSpp);
    EXPECT_EQ(scene.background.z, 1e6f);
    EXPECT_EQ(scene.cylinders[0].radius, 1e9f);
    EXPECT_EQ(scene.cylinders[1].radius, 1e-30f);
}

TEST(ParseScene, UpNearlyButNotQuiteParallelIsFine) {
    // The view direction is -z; this up leans 1e-3 off it, far above the 1e-6 threshold.
    const Scene scene = parse_scene(
        R"({"camera": {"eye": [0, 0, 10], "target": [0, 0, 0], "up": [1e-3, 0, 1]}, "cylinders": []})",
        "scene.json");
    expect_vec3(scene.camera.up, 1e-3f, 0, 1);
}

// --- Invalid fields, one rule per case ------------------------------------------------

// `literal` is JSON text put at `pointer` in the full scene; empty removes the key.
struct BadField {
    const char *name;
    const char *pointer;
    std::string literal;
    const char *message;
};

// Failures then name the case rather than dump its bytes.
void PrintTo(const BadField &field, std::ostream *out) { *out << field.name; }

std::string with_field(const std::string &pointer, const std::string &literal) {
    json scene = json::parse(kFullScene);
    const json::json_pointer where(pointer);
    if (literal.empty()) {
        scene.at(where.parent_pointer()).erase(where.back());
        return scene.dump();
    }
    // Through a placeholder, so literals json cannot hold (1e400) still get in.
    scene[where] = "@placeholder@";
    std::string text = scene.dump();
    text.replace(text.find("\"@placeholder@\""), 15, literal);
    return text;
}

class BadFieldTest : public testing::TestWithParam<BadField> {};

TEST_P(BadFieldTest, IsRejectedNamingSourceFieldAndValue) {
    EXPECT_EQ(error_for(with_field(GetParam().pointer, GetParam().literal)), GetParam().message);
}

const BadField kBadFields[] = {
    // Missing required keys.
    {"NoCylinders", "/cylinders", "", "scene.json: cylinders is missing"},
    {"NoEye", "/camera/eye", "", "scene.json: camera.eye is missing"},
    {"NoTarget", "/camera/target", "", "scene.json: camera.target is missing"},
    {"NoBase", "/cylinders/0/base", "", "scene.json: cylinders[0].base is missing"},
    {"NoTop", "/cylinders/1/top", "", "scene.json: cylinders[1].top is missing"},
    {"NoRadius", "/cylinders/1/radius", "", "scene.json: cylinders[1].radius is missing"},
    {"NoDirection", "/lights/1/direction", "", "scene.json: lights[1].direction is missing (or give a position, for a point light)"},

    // Unknown keys.
    {"UnknownTopLevel", "/extra", "1",
     "scene.json: extra is not a known key (known: version, camera, image, background, ambient, lights, "
     "shadows, cylinders, ambient_occlusion, material, fog, tubes)"},
    {"UnknownCamera", "/camera/position", "[0,0,0]",
     "scene.json: camera.position is not a known key (known: eye, target, up, fov, projection, height)"},
    {"UnknownImage", "/image/samples", "4",
     "scene.json: image.samples is not a known key (known: width, height, spp)"},
    {"UnknownLight", "/lights/1/intensity", "2",
     "scene.json: lights[1].intensity is not a known key (known: direction, color, space, position, falloff)"},
    {"UnknownCylinder", "/cylinders/0/colour", "[1,1,1]",
     "scene.json: cylinders[0].colour is not a known key: did you mean color? (known: base, top, radius, radii, color, "
     "caps, specular, object)"},
    {"MistypedRadius", "/cylinders/0/raduis", "1",
     "scene.json: cylinders[0].raduis is not a known key: did you mean radius? (known: base, top, radius, radii, color, "
     "caps, specular, object)"},
    {"MistypedCameraKey", "/camera/Traget", "[0,0,0]",
     "scene.json: camera.Traget is not a known key: did you mean target? (known: eye, target, up, fov, projection, height)"},
    {"MistypedShortKey", "/camera/fob", "30",
     "scene.json: camera.fob is not a known key: did you mean fov? (known: eye, target, up, fov, projection, height)"},
    {"OneEditOffAShortKey", "/camera/ip", "[0,1,0]",
     "scene.json: camera.ip is not a known key: did you mean up? (known: eye, target, up, fov, projection, height)"},
    {"TwoEditsOffAShortKey", "/camera/xyz", "[0,1,0]",  // "eye" is two edits off, one too many for 3 letters
     "scene.json: camera.xyz is not a known key (known: eye, target, up, fov, projection, height)"},
    {"UnknownOddKey", "/cylinders/0/a b\nc", "1",
     "scene.json: cylinders[0].\"a b\\nc\" is not a known key (known: base, top, radius, radii, color, caps, specular, object)"},

    // Wrong types.
    {"TopLevelCameraNotObject", "/camera", "[]", "scene.json: camera must be an object, got []"},
    {"ImageNotObject", "/image", "5", "scene.json: image must be an object, got 5"},
    {"LightsNotArray", "/lights", "{}", "scene.json: lights must be an array, got {}"},
    {"CylindersNotArray", "/cylinders", "{\"a\":1}", "scene.json: cylinders must be an array, got {\"a\":1}"},
    {"LightNotObject", "/lights/0", "3", "scene.json: lights[0] must be an object, got 3"},
    {"CylinderNotObject", "/cylinders/1", "null", "scene.json: cylinders[1] must be an object, got null"},
    {"Vec3TooShort", "/camera/eye", "[1,2]", "scene.json: camera.eye must be an array of 3 numbers, got [1,2]"},
    {"Vec3TooLong", "/cylinders/1/base", "[1,2,3,4]",
     "scene.json: cylinders[1].base must be an array of 3 numbers, got [1,2,3,4]"},
    {"Vec3AsString", "/background", "\"0,0,0\"",
     "scene.json: background must be an array of 3 numbers or \"transparent\", got \"0,0,0\""},
    {"Vec3StringComponent", "/camera/target/1", "\"1\"",
     "scene.json: camera.target[1] must be a number, got \"1\""},
    {"Vec3NullComponent", "/lights/0/direction/2", "null",
     "scene.json: lights[0].direction[2] must be a number, got null"},
    {"RadiusString", "/cylinders/0/radius", "\"1\"", "scene.json: cylinders[0].radius must be a number, got \"1\""},
    {"FovBool", "/camera/fov", "true", "scene.json: camera.fov must be a number, got true"},
    {"AmbientString", "/ambient", "\"0.1\"", "scene.json: ambient must be a number, got \"0.1\""},
    {"CapsNumber", "/cylinders/1/caps", "1", "scene.json: cylinders[1].caps must be true, false, \"flat\", \"round\" or \"none\", got 1"},
    {"ShadowsString", "/shadows", "\"yes\"", "scene.json: shadows must be true or false, got \"yes\""},
    {"WidthFraction", "/image/width", "2.5", "scene.json: image.width must be an integer, got 2.5"},
    {"WidthPointZero", "/image/width", "2.0", "scene.json: image.width must be an integer, got 2.0"},
    {"HeightString", "/image/height", "\"2\"", "scene.json: image.height must be an integer, got \"2\""},
    {"SppExponent", "/image/spp", "1e1", "scene.json: image.spp must be an integer, got 1e1"},
    {"VersionFraction", "/version", "1.5", "scene.json: version must be an integer, got 1.5"},

    // Numbers beyond a float, or a double.
    {"ColorBeyondFloat", "/cylinders/0/color/0", "1e39",
     "scene.json: cylinders[0].color[0] must be within float range, got 1e39"},
    {"AmbientBeyondFloat", "/ambient", "-1e39", "scene.json: ambient must be within float range, got -1e39"},
    {"DirectionBeyondFloat", "/lights/1/direction/2", "3.5e38",
     "scene.json: lights[1].direction[2] must be within float range, got 3.5e38"},
    {"FovBeyondDouble", "/camera/fov", "1e400", "scene.json: camera.fov must be within float range, got 1e400"},
    {"BaseBeyondDouble", "/cylinders/1/base/2", "-1e400",
     "scene.json: cylinders[1].base[2] must be within float range, got -1e400"},

    // Positions and radius within kMaxCoordinate.
    {"EyeTooFar", "/camera/eye/0", "2000000000",
     "scene.json: camera.eye[0] must be between -1e9 and 1e9, got 2000000000"},
    {"TargetTooFar", "/camera/target/2", "-1.5e9",
     "scene.json: camera.target[2] must be between -1e9 and 1e9, got -1.5e9"},
    {"BaseTooFar", "/cylinders/1/base/1", "1e10",
     "scene.json: cylinders[1].base[1] must be between -1e9 and 1e9, got 1e10"},
    {"TopTooFar", "/cylinders/0/top/0", "-2e9",
     "scene.json: cylinders[0].top[0] must be between -1e9 and 1e9, got -2e9"},
    {"RadiusTooBig", "/cylinders/0/radius", "1.5e9",
     "scene.json: cylinders[0].radius must be <= 1e9, got 1.5e9"},
    {"RadiusTooBigAndNegative", "/cylinders/0/radius", "-1.5e9", "scene.json: cylinders[0].radius must be > 0, got -1.5e9"},

    // Value rules.
    {"RadiusNegative", "/cylinders/1/radius", "-1", "scene.json: cylinders[1].radius must be > 0, got -1"},
    {"RadiusZero", "/cylinders/0/radius", "0", "scene.json: cylinders[0].radius must be > 0, got 0"},
    {"RadiusZeroAsFloat", "/cylinders/0/radius", "1e-50", "scene.json: cylinders[0].radius must be > 0, got 1e-50"},
    {"BaseEqualsTop", "/cylinders/1/top", "[1,2,3]", "scene.json: cylinders[1].top must differ from base, got [1,2,3]"},
    {"BaseEqualsTopAsFloat", "/cylinders/0/top", "[0,1e-50,0]",
     "scene.json: cylinders[0].top must differ from base, got [0,1e-50,0]"},
    {"CylinderColorNegative", "/cylinders/0/color/1", "-0.5",
     "scene.json: cylinders[0].color[1] must be >= 0, got -0.5"},
    {"BackgroundNegative", "/background/2", "-1", "scene.json: background[2] must be >= 0, got -1"},
    {"LightColorNegative", "/lights/1/color/0", "-2", "scene.json: lights[1].color[0] must be >= 0, got -2"},
    {"AmbientNegative", "/ambient", "-0.1", "scene.json: ambient must be >= 0, got -0.1"},
    // Bounded so that shading cannot overflow to inf (and 0 * inf to NaN).
    {"CylinderColorHuge", "/cylinders/0/color/0", "3e38", "scene.json: cylinders[0].color[0] must be <= 1e6, got 3e38"},
    {"LightColorHuge", "/lights/0/color/2", "1000001", "scene.json: lights[0].color[2] must be <= 1e6, got 1000001"},
    {"BackgroundHuge", "/background/0", "1e7", "scene.json: background[0] must be <= 1e6, got 1e7"},
    {"AmbientHuge", "/ambient", "2e6", "scene.json: ambient must be <= 1e6, got 2e6"},
    {"ProjectionUnknown", "/camera/projection", "\"fisheye\"",
     "scene.json: camera.projection must be \"perspective\" or \"orthographic\", got \"fisheye\""},
    {"ProjectionNotAString", "/camera/projection", "1",
     "scene.json: camera.projection must be \"perspective\" or \"orthographic\", got 1"},
    {"OrthographicWithoutHeight", "/camera/projection", "\"orthographic\"", "scene.json: camera.height is missing"},
    {"HeightOfAPerspective", "/camera/height", "5",
     "scene.json: camera.height is for the orthographic projection only, got 5"},
    {"HeightZero", "/camera/height", "0", "scene.json: camera.height must be > 0, got 0"},
    {"LightSpaceUnknown", "/lights/1/space", "\"view\"",
     "scene.json: lights[1].space must be \"world\" or \"camera\", got \"view\""},
    {"FovZero", "/camera/fov", "0", "scene.json: camera.fov must be > 0 and < 180, got 0"},
    {"FovNegative", "/camera/fov", "-10", "scene.json: camera.fov must be > 0 and < 180, got -10"},
    {"Fov180", "/camera/fov", "180", "scene.json: camera.fov must be > 0 and < 180, got 180"},
    {"FovAbove180", "/camera/fov", "200.5", "scene.json: camera.fov must be > 0 and < 180, got 200.5"},
    {"EyeEqualsTarget", "/camera/target", "[0,2,10]",
     "scene.json: camera.target must differ from camera.eye, got [0,2,10]"},
    {"UpZero", "/camera/up", "[0,0,0]", "scene.json: camera.up must not be the zero vector, got [0,0,0]"},
    {"UpAlongView", "/camera/up", "[0,-1.5,-10]",
     "scene.json: camera.up must not be parallel to the view direction (target - eye), got [0,-1.5,-10]"},
    {"UpAgainstView", "/camera/up", "[0,3,20]",
     "scene.json: camera.up must not be parallel to the view direction (target - eye), got [0,3,20]"},
    {"LightDirectionZero", "/lights/1/direction", "[0,0,0]",
     "scene.json: lights[1].direction must not be the zero vector, got [0,0,0]"},
    {"WidthZero", "/image/width", "0", "scene.json: image.width must be in 1..16384, got 0"},
    {"WidthTooBig", "/image/width", "16385", "scene.json: image.width must be in 1..16384, got 16385"},
    {"HeightNegative", "/image/height", "-1", "scene.json: image.height must be in 1..16384, got -1"},
    {"SppZero", "/image/spp", "0", "scene.json: image.spp must be in 1..4096, got 0"},
    {"SppTooBig", "/image/spp", "4097", "scene.json: image.spp must be in 1..4096, got 4097"},
    // 2^32 + 1 and -(2^32 - 1) both become 1 if narrowed to int before the check.
    {"WidthWrapsToOne", "/image/width", "4294967297",
     "scene.json: image.width must be in 1..16384, got 4294967297"},
    {"HeightWrapsToOne", "/image/height", "-4294967295",
     "scene.json: image.height must be in 1..16384, got -4294967295"},
    {"WidthBeyondUint64", "/image/width", "99999999999999999999",
     "scene.json: image.width must be an integer, got 99999999999999999999"},
    {"VersionTwo", "/version", "2", "scene.json: version must be 1, got 2"},
    {"VersionZero", "/version", "0", "scene.json: version must be 1, got 0"},
};

INSTANTIATE_TEST_SUITE_P(ParseScene, BadFieldTest, testing::ValuesIn(kBadFields),
                         [](const testing::TestParamInfo<BadField> &info) { return std::string(info.param.name); });

// The file never wrote the default: the message says it is one, and what would do.
TEST(ParseScene, DefaultUpParallelToViewIsRejected) {
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 5, 0], "target": [0, 0, 0]}, "cylinders": []})"),
              "scene.json: camera.up (default [0,1,0]) must not be parallel to the view direction (target - eye): "
              "set camera.up, for example to [0,0,1]");
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, -10, 1e-8], "target": [0, 0, 0]}, "cylinders": []})"),
              "scene.json: camera.up (default [0,1,0]) must not be parallel to the view direction (target - eye): "
              "set camera.up, for example to [1,0,0]");
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 1, 0]}, "cylinders": []})"),
              "scene.json: camera.up must not be parallel to the view direction (target - eye), got [0,1,0]");
}

TEST(ParseScene, UpWithinThresholdOfViewIsRejected) {
    // 1e-8 off the -z view direction: below the 1e-6 threshold, so parallel.
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 0, 10], "target": [0, 0, 0], "up": [1e-8, 0, 1]},
                            "cylinders": []})"),
              "scene.json: camera.up must not be parallel to the view direction (target - eye), got [1e-8,0,1]");
}

TEST(ParseScene, TooManyCylindersIsRejected) {
    // The count is checked before the elements, so placeholders suffice.
    std::string text = R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [0)";
    text.reserve(text.size() + 2 * (kMaxCylinders + 1) + 2);
    for (unsigned i = 0; i < kMaxCylinders; ++i) text += ",0";
    text += "]}";
    EXPECT_EQ(error_for(text), "scene.json: cylinders must have at most 16777215 entries, got 16777216");
}

TEST(ParseScene, TooManyLightsIsRejected) {
    std::string text = R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [], "lights": [0)";
    for (unsigned i = 0; i < kMaxLights; ++i) text += ",0";
    text += "]}";
    EXPECT_EQ(error_for(text), "scene.json: lights must have at most 1024 entries, got 1025");
}

TEST(ParseScene, TopLevelMustBeAnObject) {
    EXPECT_EQ(error_for("[1, 2]"), "scene.json: top level must be an object, got [1,2]");
    EXPECT_EQ(error_for("\"scene\""), "scene.json: top level must be an object, got \"scene\"");
}

TEST(ParseScene, HugeLiteralAtTopLevelIsRejected) {
    EXPECT_EQ(error_for("1e400"), "scene.json: top level must be within float range, got 1e400");
}

// simdjson gives up on exponents of many digits; nlohmann, which read scenes before,
// does not, and the loader takes its value. The first is the fuzzer's finding.
TEST(ParseScene, NumbersWithLongExponentsAreReadAsBefore) {
    const Scene scene = parse_scene(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [],
        "lights": [{"direction": [-1, -2, -35555555555555555555555555555555555555551e-455555555555555555555]}],
        "ambient": 1e00000000000000000000001, "background": [0e99999999999999999999, 0, 0]})",
                                    "scene.json");
    expect_vec3(scene.lights.at(0).direction, -1, -2, 0);
    EXPECT_EQ(scene.ambient, 10);
    EXPECT_EQ(scene.background.x, 0);
    EXPECT_EQ(error_for(with_field("/ambient", "1e00000000000000000000039")),
              "scene.json: ambient must be within float range, got 1e00000000000000000000039");
}

// --- Duplicate keys -------------------------------------------------------------------

TEST(ParseScene, DuplicateKeysAreRejectedWithTheirPath) {
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0], "fov": 30, "fov": 40},
                            "cylinders": []})"),
              "scene.json: camera.fov appears twice");
    EXPECT_EQ(error_for(R"({"cylinders": [], "camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": []})"),
              "scene.json: cylinders appears twice");
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [
                              {"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1},
                              {"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1, "radius": 2}]})"),
              "scene.json: cylinders[1].radius appears twice");
    EXPECT_EQ(error_for(R"({"lights": [[], {"a": {"b": [{}, {"x": 1, "x": 1}]}}]})"),
              "scene.json: lights[1].a.b[1].x appears twice");
}

TEST(ParseScene, SameKeyInSiblingObjectsIsFine) {
    const Scene scene = parse_scene(
        R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "lights": [{"direction": [0, 0, 1]},
            {"direction": [0, 1, 0]}], "cylinders": []})",
        "scene.json");
    EXPECT_EQ(scene.lights.size(), 2u);
}

// --- JSON syntax ----------------------------------------------------------------------

void expect_syntax_error(std::string_view text, const std::string &position) {
    const std::string message = error_for(text);
    EXPECT_EQ(message.rfind("scene.json: invalid JSON: ", 0), 0u) << message;
    EXPECT_NE(message.find(position), std::string::npos) << message;
    EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(ParseScene, SyntaxErrorsNameTheSourceAndPosition) {
    expect_syntax_error("{\n  \"cylinders\": [],\n}", "trailing comma at line 2, column 18");
    expect_syntax_error("", "line 1, column 1");
    expect_syntax_error("{\"cylinders\": []} x", "line 1, column 19");
    expect_syntax_error("{\"a\": [1 2]}", "missing comma before line 1, column 10?");
    expect_syntax_error("{\n  \"cylinders\": [],\n  \"ambient\": }", "(line 3, column 14)");
}

// nlohmann alone would stop at a NUL and accept the scene before it.
TEST(ParseScene, NulBytesAreRejected) {
    EXPECT_EQ(error_for(std::string_view("{\"cylinders\": []}\0x", 19)),
              "scene.json: invalid JSON: NUL byte (line 1, column 18)");
    EXPECT_EQ(error_for(std::string_view("{\n  \"cylinders\": [\0]}", 20)),
              "scene.json: invalid JSON: NUL byte (line 2, column 17)");
}

TEST(ParseScene, SyntaxErrorKeepsNlohmannsExplanation) {
    EXPECT_EQ(error_for("{\n  \"cylinders\": [],\n  \"ambient\": }"),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected '}'; "
              "expected '[', '{', or a literal (line 3, column 14)");
}

// Every proper prefix of a scene is unfinished JSON, whatever the cut.
TEST(ParseScene, TruncatedAnywhereIsASyntaxError) {
    const std::string_view full = kFullScene;
    for (std::size_t size = 0; size < full.size(); ++size) {
        SCOPED_TRACE(size);
        const std::string message = error_for(full.substr(0, size));
        EXPECT_EQ(message.rfind("scene.json: invalid JSON: ", 0), 0u) << message;
        EXPECT_NE(message.find(" (line "), std::string::npos) << message;
    }
}

TEST(ParseScene, EmptyOrBlankFileIsASyntaxError) {
    EXPECT_EQ(error_for(""),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected end of input; "
              "expected '[', '{', or a literal (line 1, column 1)");
    EXPECT_EQ(error_for(" \n\t "),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected end of input; "
              "expected '[', '{', or a literal (line 2, column 3)");
}

TEST(ParseScene, AnythingAfterTheRootIsASyntaxError) {
    const std::string scene = R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": []})";
    for (const char *after : {" {}", "}", "]", " 1", ","}) {
        SCOPED_TRACE(after);
        const std::string message = error_for(scene + after);
        const std::size_t column = scene.size() + (after[0] == ' ' ? 2 : 1);
        EXPECT_EQ(message.rfind("scene.json: invalid JSON: syntax error while parsing value - ", 0), 0u) << message;
        EXPECT_TRUE(message.ends_with("; expected end of input (line 1, column " + std::to_string(column) + ")"))
            << message;
    }
}

// JSON has no NaN or infinity, so each spelling is a syntax error, at its first or
// second byte (the n of nan might have begun null).
TEST(ParseScene, NonFiniteSpellingsAreSyntaxErrors) {
    EXPECT_EQ(error_for(with_field("/ambient", "NaN")),
              "scene.json: invalid JSON: syntax error while parsing value - invalid literal; "
              "last read: '\"ambient\":N' (line 1, column 12)");
    for (const char *spelling : {"nan", "Infinity", "-Infinity", "inf", "-inf", "+1"}) {
        SCOPED_TRACE(spelling);
        const std::string message = error_for(with_field("/ambient", spelling));
        EXPECT_EQ(message.rfind("scene.json: invalid JSON: syntax error while parsing value - invalid ", 0), 0u)
            << message;
        EXPECT_TRUE(message.ends_with(" (line 1, column 12)") || message.ends_with(" (line 1, column 13)")) << message;
    }
}

TEST(ParseScene, DeepNestingIsAnErrorNotACrash) {
    EXPECT_EQ(error_for(std::string(100000, '[')),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected end of input; "
              "expected '[', '{', or a literal (line 1, column 100001)");
    EXPECT_EQ(error_for(std::string(100000, '[') + std::string(100000, ']')),
              "scene.json: top level must be an object, got [...]");
    std::string objects;
    for (int i = 0; i < 50000; ++i) objects += "{\"a\":";
    objects += "1" + std::string(50000, '}');
    EXPECT_EQ(error_for(with_field("/cylinders/0", objects)),
              "scene.json: cylinders[0].a is not a known key (known: base, top, radius, radii, color, caps, specular, object)");
}

// A denormal float is > 0, so it is a valid size; it must still reduce to finite values.
TEST(ParseScene, DenormalSizesAreAcceptedAndReduceToFiniteValues) {
    const Scene scene = parse_scene(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [
        {"base": [0, 0, 0], "top": [0, 1, 0], "radius": 1e-45},
        {"base": [0, 0, 0], "top": [0, 1e-45, 0], "radius": 1}]})",
                                    "scene.json");
    EXPECT_EQ(std::fpclassify(scene.cylinders[0].radius), FP_SUBNORMAL);
    EXPECT_EQ(std::fpclassify(scene.cylinders[1].top.y), FP_SUBNORMAL);
    const DeviceScene device = prepare_scene(scene);
    for (const kernel::Cylinder &cylinder : device.cylinders) {
        EXPECT_GT(cylinder.height, 0);
        expect_vec3(cylinder.axis, 0, 1, 0);
    }
}

// nlohmann skipped a UTF-8 byte order mark at the start, and the loader still does.
TEST(ParseScene, ByteOrderMarkIsSkippedAtTheStartOnly) {
    const std::string bom = "\xEF\xBB\xBF";
    expect_same(parse_scene(bom + kFullScene, "scene.json"), parse_scene(kFullScene, "scene.json"));
    const std::string message = error_for(kFullScene + bom);
    EXPECT_EQ(message.rfind("scene.json: invalid JSON: syntax error while parsing value - invalid literal; ", 0), 0u)
        << message;
}

// The bytes nlohmann quotes must not make the message itself invalid UTF-8.
TEST(ParseScene, InvalidUtf8IsASyntaxErrorWithAReadableMessage) {
    const std::string scene = R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [], )";
    EXPECT_EQ(error_for(scene + "\"x\xFF\": 1}"),
              "scene.json: invalid JSON: syntax error while parsing object key - invalid string: ill-formed "
              "UTF-8 byte; last read: '\"x\\xFF'; expected string literal (line 1, column 72)");
    EXPECT_EQ(error_for(scene + "\"ambient\": \xC3\xA9}"),
              "scene.json: invalid JSON: syntax error while parsing value - invalid literal; last read: "
              "'\"ambient\": \\xC3' (line 1, column 81)");
    EXPECT_EQ(error_for(scene + "\"\\ud800\": 1}"),
              "scene.json: invalid JSON: syntax error while parsing object key - invalid string: surrogate "
              "U+D800..U+DBFF must be followed by U+DC00..U+DFFF; last read: '\"\\ud800\"'; expected string "
              "literal (line 1, column 77)");
}

TEST(ParseScene, EscapedKeysAreTheKeysTheySpell) {
    const char *const escaped = R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [
        {"ba\u0073e": [0, 0, 0], "top": [0, 1, 0], "radius": 2}]})";
    EXPECT_EQ(parse_scene(escaped, "scene.json").cylinders.at(0).radius, 2);
    EXPECT_EQ(error_for(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]}, "cylinders": [
                  {"base": [0, 0, 0], "ba\u0073e": [0, 0, 0], "top": [0, 1, 0], "radius": 2}]})"),
              "scene.json: cylinders[0].base appears twice");
}

// A syntax error anywhere comes first; then the first broken rule in file order.
TEST(ParseScene, SyntaxErrorsComeFirstThenFileOrder) {
    const std::string start = R"({"cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": -1}], )";
    EXPECT_EQ(error_for(start + R"("ambient": [})"),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected '}'; "
              "expected '[', '{', or a literal (line 1, column 82)");
    EXPECT_EQ(error_for(start + R"("ambient": -5})"), "scene.json: cylinders[0].radius must be > 0, got -1");
}

// The commonest slips are named, with where to look, before nlohmann's words: each is
// told by the bytes next to the token nlohmann stopped at.
TEST(ParseScene, SyntaxSlipsNameTheirLikelyCause) {
    EXPECT_EQ(error_for("{\n  \"cylinders\": []\n  \"ambient\": 0.1\n}"),
              "scene.json: invalid JSON: missing comma before line 3, column 3? (syntax error while parsing "
              "object - unexpected string literal; expected '}')");
    EXPECT_EQ(error_for("{\"a\": [1 2]}"),
              "scene.json: invalid JSON: missing comma before line 1, column 10? (syntax error while parsing "
              "array - unexpected number literal; expected ']')");
    EXPECT_EQ(error_for("{\"cylinders\": [{} {}]}"),
              "scene.json: invalid JSON: missing comma before line 1, column 19? (syntax error while parsing "
              "array - unexpected '{'; expected ']')");
    EXPECT_EQ(error_for("{\"shadows\": true \"ambient\": 0}"),
              "scene.json: invalid JSON: missing comma before line 1, column 18? (syntax error while parsing "
              "object - unexpected string literal; expected '}')");
    EXPECT_EQ(error_for("{\"ambient\" 0.1}"),
              "scene.json: invalid JSON: missing colon before line 1, column 12? (syntax error while parsing "
              "object separator - unexpected number literal; expected ':')");
    EXPECT_EQ(error_for("{\n  \"cylinders\": [],\n}"),
              "scene.json: invalid JSON: trailing comma at line 2, column 18: JSON allows none before '}' "
              "(syntax error while parsing object key - unexpected '}'; expected string literal)");
    EXPECT_EQ(error_for("{\"background\": [1, 2, 3,\n]}"),
              "scene.json: invalid JSON: trailing comma at line 1, column 24: JSON allows none before ']' "
              "(syntax error while parsing value - unexpected ']'; expected '[', '{', or a literal)");
    EXPECT_EQ(error_for("{\n  // the scene\n  \"cylinders\": []\n}"),
              "scene.json: invalid JSON: comment at line 2, column 3: JSON has no comments (syntax error while "
              "parsing object key - invalid literal; last read: '{<U+000A>  /'; expected string literal)");
    EXPECT_EQ(error_for("{\"cylinders\": [] /* none */}"),
              "scene.json: invalid JSON: comment at line 1, column 18: JSON has no comments (syntax error while "
              "parsing object - invalid literal; last read: '\"cylinders\": [] /'; expected '}')");
    EXPECT_EQ(error_for("{'cylinders': []}"),
              "scene.json: invalid JSON: single quote at line 1, column 2: JSON strings use double quotes "
              "(syntax error while parsing object key - invalid literal; last read: '{''; expected string "
              "literal)");
    EXPECT_EQ(error_for("{\"ambient\": 0.1, name: 1}"),
              "scene.json: invalid JSON: unquoted key at line 1, column 18: JSON keys are strings in double "
              "quotes (syntax error while parsing object key - invalid literal; last read: '0.1, na'; expected "
              "string literal)");
    EXPECT_EQ(error_for("\nHEADER    PLANT PROTEIN\nATOM      1  N"),
              "scene.json: invalid JSON: the file does not look like JSON: it starts with 'HEADER    PLANT "
              "PROTEIN' (syntax error while parsing value - invalid literal; last read: '<U+000A>H')");
}

// Other syntax errors keep nlohmann's words alone, and a slip's marks inside a string
// or a word are no slip.
TEST(ParseScene, SyntaxErrorsWithoutAPlainCauseAreLeftAsTheyAre) {
    EXPECT_EQ(error_for("{\"ambient\": }"),
              "scene.json: invalid JSON: syntax error while parsing value - unexpected '}'; expected '[', '{', "
              "or a literal (line 1, column 13)");
    EXPECT_EQ(error_for("{\"a//b\": tru//e}"),
              "scene.json: invalid JSON: syntax error while parsing value - invalid literal; last read: "
              "'\"a//b\": tru/' (line 1, column 13)");
    EXPECT_EQ(error_for("{\"cylinders\": [],, \"ambient\": 0}"),
              "scene.json: invalid JSON: syntax error while parsing object key - unexpected ','; expected "
              "string literal (line 1, column 18)");
    EXPECT_EQ(error_for("{\"ambient\": perspective}"),
              "scene.json: invalid JSON: syntax error while parsing value - invalid literal; last read: "
              "'\"ambient\": p' (line 1, column 13)");
}

// A number is shown as the file writes it, not as the double it became.
TEST(ParseScene, NumbersAreShownAsWritten) {
    EXPECT_EQ(error_for(with_field("/cylinders/0/radius", "1e-400")),
              "scene.json: cylinders[0].radius must be > 0, got 1e-400");
    EXPECT_EQ(error_for(with_field("/cylinders/0/radius", "-0")), "scene.json: cylinders[0].radius must be > 0, got -0");
    EXPECT_EQ(error_for(with_field("/cylinders/0/radius", "-0.0E+0")),
              "scene.json: cylinders[0].radius must be > 0, got -0.0E+0");
    EXPECT_EQ(error_for(with_field("/cylinders/1/top", "[ 1.0 , 2E0,3.000 ]")),
              "scene.json: cylinders[1].top must differ from base, got [1.0,2E0,3.000]");
    EXPECT_EQ(error_for(with_field("/cylinders/0/color", R"([-0, {"1e5": [1e-400, "2"]}, 1E1, 4])")),
              "scene.json: cylinders[0].color must be an array of 3 numbers, got [-0,{\"1e5\":[1e-400,\"2\"]},"
              "1E1,4]");
    EXPECT_EQ(error_for(with_field("/image/width", "1" + std::string(200, '0'))),
              "scene.json: image.width must be an integer, got 1" + std::string(76, '0') + "...");
}

// --- Messages stay short and on one line --------------------------------------------

TEST(ParseScene, LongValuesAreAbbreviated) {
    std::string many = "[0";
    for (int i = 0; i < 1000; ++i) many += ",0";
    many += "]";
    const std::string message = error_for(with_field("/cylinders/0/color", many));
    EXPECT_EQ(message.rfind("scene.json: cylinders[0].color must be an array of 3 numbers, got [0,0,0,", 0), 0u)
        << message;
    EXPECT_LT(message.size(), 200u);
    EXPECT_EQ(message.substr(message.size() - 3), "...");
}

TEST(ParseScene, DeeplyNestedValuesAreShownShallowly) {
    const std::string nested = std::string(100000, '[') + std::string(100000, ']');
    EXPECT_EQ(error_for(with_field("/background", nested)),
              "scene.json: background must be an array of 3 numbers, got [...]");
}

// --- load_scene -----------------------------------------------------------------------

std::filesystem::path write_temp(const std::string &name, const std::string &text) {
    const std::filesystem::path path = std::filesystem::path(testing::TempDir()) / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

std::string load_error(const std::filesystem::path &path) {
    try {
        load_scene(path);
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError for " << path;
    return "";
}

TEST(LoadScene, ReadsAFile) {
    const auto path = write_temp("cylcast_scene_ok.json", kFullScene);
    expect_same(load_scene(path), parse_scene(kFullScene, "scene.json"));
    std::filesystem::remove(path);
}

// The memory estimate (render/resource_limits.h) reads the file's size and whether its
// cylinders went in chunks: the padding the parser needs is no part of that size.
TEST(LoadScene, ReportsTheFilesSizeAndWhetherItWasReadInChunks) {
    const std::string large = large_scene(3000, 2, true);
    const auto path = write_temp("cylcast_scene_report.json", large);
    LoadReport report;
    const Scene chunked = load_scene(path, {.threads = 2, .chunk_bytes = 500, .report = &report});
    EXPECT_EQ(report.text_bytes, large.size());
    EXPECT_TRUE(report.chunked);
    expect_same(chunked, parse_scene(large, "scene.json", kWhole));
    std::ofstream(path, std::ios::binary) << kFullScene;
    const Scene whole = load_scene(path, {.report = &report});
    EXPECT_EQ(report.text_bytes, std::string_view(kFullScene).size());
    EXPECT_FALSE(report.chunked);
    expect_same(whole, parse_scene(kFullScene, "scene.json"));
    std::filesystem::remove(path);
}

TEST(LoadScene, NamesTheFileInContentErrors) {
    const auto path = write_temp("cylcast_scene_bad.json", with_field("/cylinders/1/radius", "-1"));
    EXPECT_EQ(load_error(path), path.string() + ": cylinders[1].radius must be > 0, got -1");
    std::filesystem::remove(path);
}

TEST(LoadScene, MissingFileIsAnInputError) {
    EXPECT_EQ(load_error("/nonexistent-cylcast-dir/scene.json"),
              "/nonexistent-cylcast-dir/scene.json: cannot open: No such file or directory");
}

TEST(LoadScene, DirectoryIsAnInputError) {
    EXPECT_EQ(load_error("/tmp"), "/tmp: cannot read: Is a directory");
}

TEST(LoadScene, PathThroughAFileIsAnInputError) {
    const auto file = write_temp("cylcast_scene_plain.json", "{}");
    EXPECT_EQ(load_error(file / "scene.json"), (file / "scene.json").string() + ": cannot open: Not a directory");
    std::filesystem::remove(file);
}

// A scene from a pipe, whose size is known only at its end, loads like a file.
TEST(LoadScene, ReadsAStream) {
    const std::filesystem::path fifo = std::filesystem::path(testing::TempDir()) / "cylcast_scene_fifo.json";
    std::filesystem::remove(fifo);
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    std::thread writer([&] { std::ofstream(fifo, std::ios::binary) << kFullScene; });
    Scene scene = load_scene(fifo);
    writer.join();
    expect_same(scene, parse_scene(kFullScene, "scene.json"));
    std::filesystem::remove(fifo);
}

// Past simdjson's 4 GiB, refused before a byte is read (a sparse file), where reading
// it took seconds and 4 GB: the process reads less than a mebibyte meanwhile.
TEST(LoadScene, FileBeyondTheLimitIsRefusedUnread) {
    const auto path = write_temp("cylcast_scene_huge.json", "");
    std::filesystem::resize_file(path, std::uintmax_t(4) << 30);
    const std::uint64_t before = bytes_read();
    EXPECT_EQ(load_error(path), path.string() + ": is 4294967296 bytes, more than the 4 GiB a scene may be");
    EXPECT_LT(bytes_read() - before, std::uint64_t(1) << 20);
    std::filesystem::remove(path);
}

TEST(LoadScene, EveryShippedSceneLoads) {
    std::size_t loaded = 0;
    for (const auto &entry : std::filesystem::directory_iterator(std::filesystem::path(CYLCAST_SOURCE_DIR) / "scenes")) {
        if (entry.path().extension() != ".json") continue;
        SCOPED_TRACE(entry.path().string());
        EXPECT_NO_THROW(load_scene(entry.path()));
        ++loaded;
    }
    EXPECT_GT(loaded, 0u);
}

// --- apply_overrides ------------------------------------------------------------------

TEST(ApplyOverrides, ReplacesOnlyWhatIsGiven) {
    Scene scene = parse_scene(kFullScene, "scene.json");
    apply_overrides(scene, {.width = 1024, .height = std::nullopt, .spp = std::nullopt});
    EXPECT_EQ(scene.image.width, 1024);
    EXPECT_EQ(scene.image.height, 200);
    EXPECT_EQ(scene.image.spp, 4);
    apply_overrides(scene, {.width = std::nullopt, .height = 16384, .spp = 4096});
    EXPECT_EQ(scene.image.width, 1024);
    EXPECT_EQ(scene.image.height, 16384);
    EXPECT_EQ(scene.image.spp, 4096);
    apply_overrides(scene, {.width = 1, .height = 1, .spp = 1});
    EXPECT_EQ(scene.image.width, 1);
    EXPECT_EQ(scene.image.height, 1);
    EXPECT_EQ(scene.image.spp, 1);
}

TEST(ApplyOverrides, RejectsOutOfRangeValues) {
    EXPECT_EQ(error_for_overrides({.width = 0, .height = {}, .spp = {}}), "--width must be in 1..16384, got 0");
    EXPECT_EQ(error_for_overrides({.width = 16385, .height = {}, .spp = {}}),
              "--width must be in 1..16384, got 16385");
    EXPECT_EQ(error_for_overrides({.width = {}, .height = -3, .spp = {}}), "--height must be in 1..16384, got -3");
    EXPECT_EQ(error_for_overrides({.width = {}, .height = {}, .spp = 0}), "--spp must be in 1..4096, got 0");
    EXPECT_EQ(error_for_overrides({.width = {}, .height = {}, .spp = 4097}), "--spp must be in 1..4096, got 4097");
}

TEST(ApplyOverrides, RejectedOverridesLeaveTheSceneAlone) {
    Scene scene = parse_scene(kFullScene, "scene.json");
    EXPECT_THROW(apply_overrides(scene, {.width = 800, .height = 600, .spp = 0}), InputError);
    EXPECT_EQ(scene.image.width, 320);
    EXPECT_EQ(scene.image.height, 200);
    EXPECT_EQ(scene.image.spp, 4);
}

// Without a camera the scene is framed; the projection, the height and a light's space
// are read as stated.
TEST(ParseScene, CameraIsOptionalAndOrthographicAndCameraLightsAreRead) {
    Scene framed = parse_scene(R"({"cylinders": [{"base": [0,0,0], "top": [0,1,0], "radius": 1}]})", "s.json");
    EXPECT_FALSE(framed.has_camera);
    EXPECT_TRUE(parse_scene(kFullScene, "s.json").has_camera);
    Scene ortho = parse_scene(R"({"camera": {"eye": [0,0,5], "target": [0,0,0], "projection": "orthographic",
                                             "height": 2.5},
                                  "lights": [{"direction": [1,-1,-1], "space": "camera"}, {"direction": [0,-1,0],
                                              "space": "world"}],
                                  "cylinders": []})",
                              "s.json");
    EXPECT_EQ(ortho.camera.projection, Projection::orthographic);
    EXPECT_EQ(ortho.camera.height, 2.5f);
    ASSERT_EQ(ortho.lights.size(), 2u);
    EXPECT_EQ(ortho.lights[0].space, LightSpace::camera);
    EXPECT_EQ(ortho.lights[1].space, LightSpace::world);
    EXPECT_EQ(parse_scene(kFullScene, "s.json").lights[0].space, LightSpace::world);
    EXPECT_THROW(parse_scene(R"({"camera": {"eye": [0,0,5], "target": [0,0,0], "projection": "orthographic",
                                            "height": 1, "fov": 30}, "cylinders": []})", "s.json"),
                 InputError);
}

// --- tubes -----------------------------------------------------------------------------

const char *const kTubes = R"({
  "cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": 0.5, "object": 2},
                {"base": [5, 0, 0], "top": [5, 1, 0], "radius": 0.5}],
  "tubes": [{"points": [[0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 1, 0]],
             "radii": [0.5, 0.4, 0.3, 0.2, 0.1, 0.05], "colors": [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1]],
             "caps": ["flat", "none"], "specular": 0.5},
            {"points": [[3, 3, 3]], "radius": 2, "color": [0.1, 0.2, 0.3]},
            {"points": [[0, 0, 9], [0, 0, 8], [0, 0, 7]], "radius": 0.25, "colors": [[1, 0, 0], [0, 0, 1]]}]
})";

TEST(Tubes, BecomePiecesAfterTheCylindersEachTubeOneObject) {
    const Scene scene = parse_scene(kTubes, "scene.json");
    ASSERT_EQ(scene.cylinders.size(), 2u + 3 + 1 + 2);
    const auto piece = [&](std::size_t k) { return scene.cylinders[2 + k]; };
    // The repeated points are skipped, with their radii and colours.
    expect_vec3(piece(0).base, 0, 0, 0);
    expect_vec3(piece(0).top, 1, 0, 0);
    expect_vec3(piece(1).base, 1, 0, 0);
    expect_vec3(piece(1).top, 1, 1, 0);
    expect_vec3(piece(2).top, 2, 1, 0);
    EXPECT_EQ(piece(0).radius, 0.5f);
    EXPECT_EQ(piece(0).top_radius, 0.4f);
    EXPECT_EQ(piece(1).radius, 0.4f);
    EXPECT_EQ(piece(1).top_radius, 0.2f);
    EXPECT_EQ(piece(2).top_radius, 0.1f);
    expect_vec3(piece(1).color, 0, 1, 0);
    expect_vec3(piece(2).color, 1, 1, 0);
    EXPECT_EQ(piece(0).ends, (Ends{End::flat, End::round}));
    EXPECT_EQ(piece(1).ends, (Ends{End::round, End::round}));
    EXPECT_EQ(piece(2).ends, (Ends{End::round, End::open}));
    EXPECT_EQ(piece(2).specular, 0.5f);
    // A tube of one point is a sphere; colours one a segment.
    EXPECT_EQ(piece(3).base, piece(3).top);
    EXPECT_TRUE(piece(3).ends.round());
    EXPECT_EQ(piece(3).radius, 2.0f);
    EXPECT_EQ(piece(3).top_radius, -1.0f);
    expect_vec3(piece(3).color, 0.1f, 0.2f, 0.3f);
    expect_vec3(piece(5).color, 0, 0, 1);
    EXPECT_TRUE(piece(5).ends.round());
    // Objects after the cylinders' largest, tube by tube; loose cylinders stay their own.
    EXPECT_EQ(scene.cylinders[1].object, kOwnObject);
    for (std::size_t k : {0, 1, 2}) EXPECT_EQ(piece(k).object, 3u);
    EXPECT_EQ(piece(3).object, 4u);
    EXPECT_EQ(piece(4).object, 5u);
    EXPECT_EQ(piece(5).object, 5u);
}

TEST(Tubes, WithoutObjectsAmongTheCylindersAreNumberedFromZero) {
    const Scene scene = parse_scene(R"({"cylinders": [], "tubes": [{"points": [[0, 0, 0], [1, 0, 0]], "radius": 1},
                                                                   {"points": [[0, 0, 0]], "radius": 1}]})", "s.json");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    EXPECT_EQ(scene.cylinders[0].object, 0u);
    EXPECT_EQ(scene.cylinders[1].object, 1u);
    EXPECT_EQ(scene.cylinders[0].ends, kTubeCaps);
}

TEST(Tubes, ErrorsNameTheTubeThePointAndTheValue) {
    const auto tube = [](const std::string &members) {
        return error_for(R"({"cylinders": [], "tubes": [{"points": [[0, 0, 0]], "radius": 1}, {)" + members + "}]}");
    };
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [0, 2e10, 0]], "radius": 1)"),
              "scene.json: tubes[1].points[1][1] must be between -1e9 and 1e9, got 2e10");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [0, 1]], "radius": 1)"),
              "scene.json: tubes[1].points[1] must be an array of 3 numbers, got [0,1]");
    EXPECT_EQ(tube(R"("points": [], "radius": 1)"), "scene.json: tubes[1].points must have at least 1 point, got []");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0]])"), "scene.json: tubes[1].radius is missing");
    EXPECT_EQ(tube(R"("radius": 1)"), "scene.json: tubes[1].points is missing");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [1, 0, 0]], "radii": [1, 0])"),
              "scene.json: tubes[1].radii[1] must be > 0, got 0");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [1, 0, 0]], "radii": [1, 2, 3])"),
              "scene.json: tubes[1].radii must have 2 entries, one a point, got [1,2,3]");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [1, 0, 0]], "radius": 1, "radii": [1, 2])"),
              "scene.json: tubes[1].radii must not be given with \"radius\", got [1,2]");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "radius": 1, "colors": [[1, 0, 0]])"),
              "scene.json: tubes[1].colors must have 3 entries (one a point) or 2 (one a segment), got [[1,0,0]]");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0]], "radius": 1, "colors": [[1, 0, -1]])"),
              "scene.json: tubes[1].colors[0][2] must be >= 0, got -1");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0]], "radius": 1, "color": [1, 0, 0], "colors": [[1, 0, 0]])"),
              "scene.json: tubes[1].colors must not be given with \"color\", got [[1,0,0]]");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0]], "radius": 1, "caps": ["flat"])"),
              "scene.json: tubes[1].caps must be an array of 2 ends (first, last), got [\"flat\"]");
    EXPECT_EQ(tube(R"("points": [[0, 0, 0]], "radius": 1, "object": 1)"),
              "scene.json: tubes[1].object is not a known key (known: points, radius, radii, color, colors, caps, specular)");
    EXPECT_EQ(error_for(R"({"cylinders": [], "tubes": {}})"), "scene.json: tubes must be an array, got {}");
}

TEST(Tubes, ObjectsBeyondTheLimitAreRejected) {
    EXPECT_EQ(error_for(R"({"cylinders": [{"base": [0,0,0], "top": [0,1,0], "radius": 1, "object": 16777214}],
                           "tubes": [{"points": [[0,0,0]], "radius": 1}]})"),
              "scene.json: the objects of the tubes, after the cylinders' (16777215), must be at most 16777214, got "
              "16777215");
}

TEST(Tubes, ChunkedReadingGivesTheSameScene) {
    const std::string tubes = R"("tubes": [{"points": [[0, 0, 0], [1, 0, 0], [1, 1, 0]], "radius": 0.5}], )";
    for (int place = 0; place < 3; ++place) {
        std::string text = large_scene(3000, place, true);
        text.insert(1, tubes);
        const Scene whole = parse_scene(text, "scene.json", kWhole);
        ASSERT_EQ(whole.cylinders.size(), 3002u);
        EXPECT_EQ(whole.cylinders[3000].object, 0u);
        ParseOptions chunked{.threads = 2, .chunk_bytes = 500};
        LoadReport report;
        chunked.report = &report;
        const auto path = write_temp("cylcast_tubes_chunked.json", text);
        expect_same(load_scene(path, chunked), whole);
        EXPECT_TRUE(report.chunked);
        std::filesystem::remove(path);
    }
}

TEST(Tubes, EveryShareKeepsItsPiecesWithTheirIndices) {
    const auto path = write_temp("cylcast_tubes_share.json", kTubes);
    const Scene whole = load_scene(path);
    Scene joined;
    for (unsigned index = 0; index < 3; ++index) {
        const Scene share = load_scene_share(path, {index, 3});
        ASSERT_EQ(share.indices.size(), share.cylinders.size());
        for (std::size_t k = 0; k < share.cylinders.size(); ++k) {
            EXPECT_EQ(share.indices[k], joined.cylinders.size());
            joined.cylinders.push_back(share.cylinders[k]);
        }
    }
    static_cast<SceneSettings &>(joined) = whole;
    expect_same(joined, whole);
    std::filesystem::remove(path);
}

TEST(Tubes, AreWrittenAsTheirPiecesAndReadBackTheSame) {
    const Scene scene = parse_scene(kTubes, "scene.json");
    const std::string written = scene_json(scene);
    EXPECT_EQ(written.find("\"tubes\""), std::string::npos);
    expect_same(parse_scene(written, "written.json"), scene);
}

}  // namespace
}  // namespace cylcast
