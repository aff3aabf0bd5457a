// The public API (include/cylcast/cylcast.h): scenes from arrays checked as scene
// files are, rendered to the very floats of the scene file, saved as the CLI saves.
#include "cylcast/cylcast.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include "image/image_file.h"
#include "scene/scene_file.h"

namespace api = cylcast::api;

namespace {

// Two crossed cylinders, as arrays and as the scene file that states them.
struct TwoCylinders {
    std::vector<float> base{0, 0, 0, -2, 0, 0};
    std::vector<float> top{0, 2, 0, 2, 0.5f, 0};
    std::vector<double> radius{0.5, 0.25};
    std::vector<float> color{0.9f, 0.3f, 0.2f, 0.2f, 0.4f, 0.8f};
    bool caps[2] = {true, false};

    api::CylinderArrays arrays() const {
        return {api::ArrayView(base, 3), api::ArrayView(top, 3), api::ArrayView(radius, 1), api::ArrayView(color, 3),
                api::ArrayView(std::span<const bool>(caps, 2))};
    }
};

constexpr const char *kSettings = R"({"image": {"width": 48, "height": 32, "spp": 2}, "lights": [{"direction": [-1, -2, -1]}]})";
constexpr const char *kSceneFile = R"({"image": {"width": 48, "height": 32, "spp": 2}, "lights": [{"direction": [-1, -2, -1]}],
  "cylinders": [{"base": [0, 0, 0], "top": [0, 2, 0], "radius": 0.5, "color": [0.9, 0.3, 0.2], "caps": true},
                {"base": [-2, 0, 0], "top": [2, 0.5, 0], "radius": 0.25, "color": [0.2, 0.4, 0.8], "caps": false}]})";

std::string message_of(const TwoCylinders &c) {
    try {
        api::Scene::from_arrays(c.arrays(), "{}", "test");
    } catch (const api::InputError &e) {
        return e.what();
    }
    return "accepted";
}

std::filesystem::path temp_path(const std::string &name) {
    return std::filesystem::temp_directory_path() / ("cylcast_api_test_" + std::to_string(getpid()) + "_" + name);
}

bool same_bits(const std::vector<float> &a, const std::vector<float> &b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// The InputError's message, in full.
#define EXPECT_THROW_WITH(call, message)                          \
    try {                                                         \
        call;                                                     \
        ADD_FAILURE() << "accepted";                              \
    } catch (const api::InputError &e) {                          \
        EXPECT_STREQ(e.what(), message);                          \
    }

}  // namespace

TEST(Api, ArraysRenderAsTheSceneFileOnBothBackends) {
    const TwoCylinders c;
    const api::Scene arrays = api::Scene::from_arrays(c.arrays(), kSettings);
    const std::filesystem::path file = temp_path("two.json");
    {
        FILE *out = std::fopen(file.c_str(), "w");
        std::fputs(kSceneFile, out);
        std::fclose(out);
    }
    const api::Scene loaded = api::Scene::load(file);
    std::filesystem::remove(file);
    for (api::Backend backend : {api::Backend::cpu, api::Backend::vulkan}) {
        for (api::Aov aov : {api::Aov::color, api::Aov::depth, api::Aov::normal}) {
            const api::Image a = api::render(arrays, aov, {.backend = backend});
            EXPECT_EQ(a.values.size(), 48u * 32u * a.channels);
            EXPECT_TRUE(same_bits(a.values, api::render(loaded, aov, {.backend = backend}).values)) << api::name_of(aov);
        }
        const api::Image ids = api::render(arrays, api::Aov::id, {.backend = backend});
        EXPECT_EQ(ids.ids, api::render(loaded, api::Aov::id, {.backend = backend}).ids);
        EXPECT_NE(std::count(ids.ids.begin(), ids.ids.end(), 2u), 0);
    }
}

TEST(Api, StridedArraysAreReadWhereTheyLie) {
    // The bases in a column-major 3 x 2 block: rows 1 element apart, columns 2.
    const TwoCylinders c;
    const std::vector<double> base_columns{0, -2, 0, 0, 0, 0};
    api::CylinderArrays arrays = c.arrays();
    arrays.base = api::ArrayView(base_columns.data(), api::Element::float64, 2, 3, sizeof(double), 2 * sizeof(double));
    const float one_radius = 0.5f;
    arrays.radius = api::ArrayView(&one_radius, api::Element::float32, 2, 1, 0, 0);  // one value for every row
    api::CylinderArrays same = c.arrays();
    const std::vector<double> radius{0.5, 0.5};
    same.radius = api::ArrayView(radius, 1);
    EXPECT_EQ(api::render(api::Scene::from_arrays(arrays, kSettings), api::Aov::id, {.backend = api::Backend::cpu}).ids,
              api::render(api::Scene::from_arrays(same, kSettings), api::Aov::id, {.backend = api::Backend::cpu}).ids);
}

TEST(Api, BadArraysAreNamedWithRowAndValue) {
    TwoCylinders c;
    c.radius[1] = -1;
    EXPECT_EQ(message_of(c), "test: radius[1] must be > 0, got -1");
    c = {};
    c.base[4] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(message_of(c), "test: base[1][1] must be a finite number, got nan");
    c = {};
    c.top[3] = -2, c.top[4] = 0;
    EXPECT_EQ(message_of(c), "test: top[1] must differ from base[1], got [-2, 0, 0]");
    c = {};
    c.color[2] = 2e6;
    EXPECT_EQ(message_of(c), "test: color[0][2] must be <= 1e6, got 2e+06");
    c = {};
    c.top[0] = 2e9;
    EXPECT_EQ(message_of(c), "test: top[0][0] must be between -1e9 and 1e9, got 2e+09");
    // The radius is held to the rules after rounding to a float, as in a scene file
    // (scene/cylinder_rules.h): one that rounds to zero is shown as given, one past the
    // bound as the float it became.
    c = {};
    c.radius[0] = 1e-50;
    EXPECT_EQ(message_of(c), "test: radius[0] must be > 0, got 1e-50");
    c = {};
    c.radius[1] = 1000000100;
    EXPECT_EQ(message_of(c), "test: radius[1] must be between -1e9 and 1e9, got 1000000128");
    c = {};
    c.radius[1] = 1e39;
    EXPECT_EQ(message_of(c), "test: radius[1] must be within float range, got 1e+39");
    c = {};
    c.top.resize(3);
    EXPECT_EQ(message_of(c), "test: top must have a row for each of the 2 cylinders, got 1");
    api::CylinderArrays arrays = TwoCylinders{}.arrays();
    std::swap(arrays.radius, arrays.caps);
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: radius must be an array of numbers");
    arrays.radius = arrays.caps;
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: caps must be an array of booleans");
    arrays.base = {};
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: base is missing");
}

TEST(Api, SettingsAreReadAsTheSceneFileReadsThem) {
    const TwoCylinders c;
    EXPECT_THROW_WITH(
        api::Scene::from_arrays(c.arrays(), R"({"camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 200}})", "s"),
        "s: camera.fov must be > 0 and < 180, got 200");
    EXPECT_THROW_WITH(api::Scene::from_arrays(c.arrays(), R"({"cylinders": []})"),
                      "scene: cylinders must not be in a defaults file, which holds no geometry, got []");
    const api::Scene framed = api::Scene::from_arrays(c.arrays(), kSettings);
    EXPECT_EQ(framed.width(), 48u);
    EXPECT_EQ(framed.cylinder_count(), 2u);
}

// A reader's warning is the scene's first; the style is the load's.
TEST(Api, LoadedMoleculesTakeTheirStyleAndWarn) {
    const std::filesystem::path ions = temp_path("ions.pdb");
    std::ofstream(ions) << "HETATM    1 NA    NA A   1       0.000   0.000   0.000  1.00  0.00          NA\n"
                           "HETATM    2 CL   CL  A   2       5.000   0.000   0.000  1.00  0.00          CL\nEND\n";
    const api::Scene scene = api::Scene::load(ions);
    EXPECT_EQ(scene.cylinder_count(), 2u);
    EXPECT_EQ(scene.warnings(), std::vector<std::string>{ions.string() + ": 2 atoms and no bonds: drawn as spheres"});
    std::filesystem::remove(ions);
    const std::filesystem::path water = temp_path("water.pdb");
    std::ofstream(water) << "HETATM    1  O   HOH A   1       0.000   0.000   0.000  1.00  0.00           O\n"
                            "HETATM    2  H1  HOH A   1       0.957   0.000   0.000  1.00  0.00           H\n"
                            "HETATM    3  H2  HOH A   1      -0.240   0.927   0.000  1.00  0.00           H\nEND\n";
    api::LoadOptions options;
    options.molecule.style = api::MoleculeStyle::ball_and_stick;
    EXPECT_EQ(api::Scene::load(water, options).cylinder_count(), 4u + 3u);  // two bonds' halves, three balls
    EXPECT_EQ(api::Scene::load(water).cylinder_count(), 4u);
    EXPECT_TRUE(api::Scene::load(water).warnings().empty());
    std::filesystem::remove(water);
}

TEST(Api, SaveWritesWhatTheRenderWrites) {
    const TwoCylinders c;
    const api::Scene scene = api::Scene::from_arrays(c.arrays(), kSettings);
    const api::Image depth = api::render(scene, api::Aov::depth, {.backend = api::Backend::cpu});
    const std::filesystem::path path = temp_path("depth.pfm");
    api::save(depth, path);
    const cylcast::Image read = cylcast::read_image(path);
    std::filesystem::remove(path);
    EXPECT_TRUE(same_bits(depth.values, std::vector<float>(read.samples.begin(), read.samples.end())));
    EXPECT_THROW(api::save(api::render(scene, api::Aov::id, {.backend = api::Backend::cpu}), temp_path("id.pfm")),
                 api::InputError);
}

TEST(Api, CheckAgreesOnLavapipe) {
    const TwoCylinders c;
    const api::CheckResult result = api::check(api::Scene::from_arrays(c.arrays(), kSettings));
    EXPECT_TRUE(result.pass);
    EXPECT_TRUE(result.exact);
    ASSERT_EQ(result.aovs.size(), 4u);
    for (const api::AovComparison &a : result.aovs) EXPECT_EQ(a.identical, 48u * 32u) << api::name_of(a.aov);
}

TEST(Api, ACancelFlagSetStopsTheRender) {
    const TwoCylinders c;
    const std::atomic<bool> cancel{true};
    EXPECT_THROW(api::render(api::Scene::from_arrays(c.arrays(), kSettings), api::Aov::color,
                             {.backend = api::Backend::cpu, .cancel = &cancel}),
                 api::Cancelled);
}

namespace {

// Two tubes as a ragged array and as the scene file's "tubes", after one cylinder.
struct TwoTubes {
    std::vector<double> points{0, 0, 0, 1, 0, 0, 1, 1, 0, 1, 1, 0, -1, 1, 0, -1, -1, 1};
    std::vector<std::int64_t> offsets{0, 4, 6};
    std::vector<float> radius{0.3f, 0.2f, 0.2f, 0.25f, 0.1f, 0.15f};
    std::vector<float> color{0.9f, 0.3f, 0.2f, 0.2f, 0.4f, 0.8f};  // one a tube

    api::TubeArrays arrays() const {
        return {api::ArrayView(points, 3), api::ArrayView(offsets), api::ArrayView(radius, 1), api::ArrayView(color, 3),
                api::End::flat, api::End::round};
    }
};

constexpr const char *kTubesFile = R"({"image": {"width": 48, "height": 32, "spp": 2}, "lights": [{"direction": [-1, -2, -1]}],
  "cylinders": [{"base": [0, 0, 0], "top": [0, 2, 0], "radius": 0.5, "color": [0.9, 0.3, 0.2], "caps": true},
                {"base": [-2, 0, 0], "top": [2, 0.5, 0], "radius": 0.25, "color": [0.2, 0.4, 0.8], "caps": false}],
  "tubes": [{"points": [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0]], "radii": [0.3, 0.2, 0.2, 0.25],
             "color": [0.9, 0.3, 0.2], "caps": ["flat", "round"]},
            {"points": [[-1, 1, 0], [-1, -1, 1]], "radii": [0.1, 0.15], "color": [0.2, 0.4, 0.8], "caps": ["flat", "round"]}]})";

std::string tube_message(const TwoTubes &t) {
    try {
        api::Scene::from_arrays(TwoCylinders{}.arrays(), t.arrays(), "{}", "test");
    } catch (const api::InputError &e) {
        return e.what();
    }
    return "accepted";
}

}  // namespace

TEST(Api, TubesFromARaggedArrayAreTheSceneFilesTubes) {
    const api::Scene arrays = api::Scene::from_arrays(TwoCylinders{}.arrays(), TwoTubes{}.arrays(), kSettings);
    const std::filesystem::path file = temp_path("tubes.json");
    {
        FILE *out = std::fopen(file.c_str(), "w");
        std::fputs(kTubesFile, out);
        std::fclose(out);
    }
    const api::Scene loaded = api::Scene::load(file);
    std::filesystem::remove(file);
    EXPECT_EQ(arrays.cylinder_count(), 2u + 2 + 1);
    EXPECT_EQ(loaded.cylinder_count(), arrays.cylinder_count());
    for (api::Aov aov : {api::Aov::color, api::Aov::depth}) {
        EXPECT_TRUE(same_bits(api::render(arrays, aov, {.backend = api::Backend::cpu}).values,
                              api::render(loaded, aov, {.backend = api::Backend::cpu}).values));
    }
    EXPECT_EQ(api::render(arrays, api::Aov::id, {.backend = api::Backend::cpu}).ids,
              api::render(loaded, api::Aov::id, {.backend = api::Backend::cpu}).ids);
    // Tubes alone, one radius and no colour.
    TwoTubes t;
    api::TubeArrays only = t.arrays();
    const float one = 0.2f;
    only.radius = api::ArrayView(&one, api::Element::float32, 6, 1, 0, 0);
    only.color = {};
    EXPECT_EQ(api::Scene::from_arrays({}, only).cylinder_count(), 3u);
}

TEST(Api, BadTubeArraysAreNamedWithRowAndValue) {
    TwoTubes t;
    t.points[7] = 2e10;
    EXPECT_EQ(tube_message(t), "test: tubes.points[2][1] must be between -1e9 and 1e9, got 2e+10");
    t = {};
    t.radius[5] = 0;
    EXPECT_EQ(tube_message(t), "test: tubes.radius[5] must be > 0, got 0");
    t = {};
    t.offsets = {0, 4, 4, 6};
    EXPECT_EQ(tube_message(t), "test: tubes.color must have a row for each of the 6 points or each of the 3 tubes, got 2");
    t.color.resize(9);
    EXPECT_EQ(tube_message(t), "test: tubes.offsets[2] must be > tubes.offsets[1] (4) and <= 6, got 4");
    t = {};
    t.offsets = {1, 4, 6};
    EXPECT_EQ(tube_message(t), "test: tubes.offsets[0] must be 0, got 1");
    t.offsets = {0, 4, 5};
    EXPECT_EQ(tube_message(t), "test: tubes.offsets[2] must be 6, the number of points, got 5");
    t.offsets = {};
    EXPECT_EQ(tube_message(t), "test: tubes.offsets must have T + 1 entries for T tubes, got none");
    t = {};
    t.radius.pop_back();
    EXPECT_EQ(tube_message(t), "test: tubes.radius must have a row for each of the 6 points, got 5");
    const TwoTubes held;
    api::TubeArrays capped = held.arrays();
    capped.last_cap = api::End(7);
    EXPECT_THROW_WITH(api::Scene::from_arrays({}, capped),
                      "scene: tubes' caps must be End::flat, End::round or End::none, got 7");
}

TEST(Api, ConesAndEndsFromArraysAreTheSceneFilesRadiiAndCaps) {
    const TwoCylinders c;
    api::CylinderArrays arrays = c.arrays();
    const std::vector<double> top_radius{0.25, 0.25};
    const std::vector<float> ends{1, 1, 0, 2};  // round, round; flat, none
    arrays.caps = {};
    arrays.top_radius = api::ArrayView(top_radius, 1);
    arrays.ends = api::ArrayView(ends, 2);
    const std::filesystem::path file = temp_path("cones.json");
    {
        FILE *out = std::fopen(file.c_str(), "w");
        std::fputs(R"({"image": {"width": 48, "height": 32, "spp": 2}, "lights": [{"direction": [-1, -2, -1]}],
  "cylinders": [{"base": [0, 0, 0], "top": [0, 2, 0], "radii": [0.5, 0.25], "color": [0.9, 0.3, 0.2], "caps": "round"},
                {"base": [-2, 0, 0], "top": [2, 0.5, 0], "radius": 0.25, "color": [0.2, 0.4, 0.8], "caps": ["flat", "none"]}]})",
                   out);
        std::fclose(out);
    }
    const api::Scene loaded = api::Scene::load(file);
    std::filesystem::remove(file);
    const api::Scene scene = api::Scene::from_arrays(arrays, kSettings);
    EXPECT_TRUE(same_bits(api::render(scene, api::Aov::color, {.backend = api::Backend::cpu}).values,
                          api::render(loaded, api::Aov::color, {.backend = api::Backend::cpu}).values));
    std::vector<float> bad_ends{1, 3, 0, 2};
    arrays.ends = api::ArrayView(bad_ends, 2);
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: ends[0][1] must be 0 (flat), 1 (round) or 2 (none), got 3");
    arrays.ends = api::ArrayView(ends, 2);
    arrays.caps = c.arrays().caps;
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: ends must not be given with caps");
    arrays.caps = {};
    const std::vector<double> zero{0, 0.25};
    arrays.radius = api::ArrayView(zero, 1);
    const std::vector<double> zero_top{0, 0.25};
    arrays.top_radius = api::ArrayView(zero_top, 1);
    EXPECT_THROW_WITH(api::Scene::from_arrays(arrays), "scene: top_radius[0] must not both be 0, got 0");
}

// Each pixel's object is the id of its surface's first piece; a cylinder of its own keeps its id.
TEST(Api, TheObjectAovIsTheFirstPiecesId) {
    const api::Scene scene = api::Scene::from_arrays(TwoCylinders{}.arrays(), TwoTubes{}.arrays(), kSettings);
    for (api::Backend backend : {api::Backend::cpu, api::Backend::vulkan}) {
        const api::Image ids = api::render(scene, api::Aov::id, {.backend = backend});
        const api::Image objects = api::render(scene, api::Aov::object, {.backend = backend});
        EXPECT_EQ(objects.channels, 0u);
        ASSERT_EQ(objects.ids.size(), ids.ids.size());
        const std::uint32_t expected[] = {0, 1, 2, 3, 3, 5};  // by id: the tubes' pieces are 3, 4 and 5
        for (std::size_t i = 0; i < ids.ids.size(); ++i) EXPECT_EQ(objects.ids[i], expected[ids.ids[i]]) << i;
        EXPECT_NE(std::count(ids.ids.begin(), ids.ids.end(), 4u), 0);
    }
}
