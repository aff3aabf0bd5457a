// The SWC and CSV importers (src/import/): each rule of docs/importers.md and each
// error of docs/bad-input.md's SWC and CSV sections, cylinder by cylinder.
#include "import/csv.h"
#include "import/formats.h"
#include "import/hdf5.h"
#include "import/import.h"
#include "import/swc.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "render/frame_setup.h"
#include "scene/hdf5_table.h"
#include "scene/scene_file.h"
#include "scene/scene_writer.h"
#include "scene/warnings.h"
#include "util/error.h"

namespace cylcast {
namespace {

using glm::vec3;

template <class Parse>
std::string error_of(Parse parse, std::string_view text, const char *source) {
    try {
        parse(text, source);
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError for: " << text;
    return "";
}

std::string swc_error(std::string_view text) {
    return error_of([](std::string_view t, const std::string &s) { return parse_swc(t, s); }, text, "neuron.swc");
}
std::string csv_error(std::string_view text) {
    return error_of([](std::string_view t, const std::string &s) { return parse_csv(t, s); }, text, "pipes.csv");
}

void expect_cylinder(const CylinderDesc &c, vec3 base, vec3 top, float radius, vec3 color, bool caps = true) {
    EXPECT_EQ(c.base, base);
    EXPECT_EQ(c.top, top);
    EXPECT_EQ(c.radius, radius);
    EXPECT_EQ(c.color, color);
    EXPECT_EQ(c.ends, caps ? kCapped : kOpen);
}

// An SWC piece: from base, radius r0, to top, radius r1, both ends round, in `object`.
void expect_cone(const CylinderDesc &c, vec3 base, float r0, vec3 top, float r1, vec3 color, std::uint32_t object = 0) {
    EXPECT_EQ(c.base, base);
    EXPECT_EQ(c.top, top);
    EXPECT_EQ(c.radius, r0);
    EXPECT_EQ(c.radius_at_top(), r1);
    EXPECT_EQ(c.top_radius, r1 == r0 ? -1.0f : r1);
    EXPECT_EQ(c.color, color);
    EXPECT_EQ(c.ends, (Ends{End::round, End::round}));
    EXPECT_EQ(c.object, object);
}

// Every scene an importer returns must reduce to what the renderers assume.
void expect_renderable(const Scene &scene) {
    const DeviceScene device = prepare_scene(scene, 1);
    ASSERT_EQ(device.cylinders.size(), scene.cylinders.size());
    for (const kernel::Cylinder &c : device.cylinders) {
        EXPECT_TRUE(std::isfinite(c.height) && c.height > 0);
        EXPECT_TRUE(std::isfinite(c.axis.x) && std::isfinite(c.axis.y) && std::isfinite(c.axis.z));
    }
}

const vec3 kSoma = swc_type_color(1), kAxon = swc_type_color(2), kBasal = swc_type_color(3),
           kApical = swc_type_color(4), kOther = swc_type_color(0);

// ---- SWC ----------------------------------------------------------------------

TEST(Swc, PaletteHasFiveDistinctColoursAndOneForAllOtherTypes) {
    const std::set<std::tuple<float, float, float>> distinct{{kSoma.x, kSoma.y, kSoma.z},
                                                              {kAxon.x, kAxon.y, kAxon.z},
                                                              {kBasal.x, kBasal.y, kBasal.z},
                                                              {kApical.x, kApical.y, kApical.z},
                                                              {kOther.x, kOther.y, kOther.z}};
    EXPECT_EQ(distinct.size(), 5u);
    for (std::int64_t type : {5, 6, 7, 8, 1000}) EXPECT_EQ(swc_type_color(type), kOther) << type;
    for (vec3 c : {kSoma, kAxon, kBasal, kApical, kOther})
        for (int i = 0; i < 3; ++i) EXPECT_TRUE(c[i] >= 0 && c[i] <= 1);
}

TEST(Swc, ShuffledLinesCommentsTabsAndCrlfGiveCylindersInTheChildsFileOrder) {
    const Scene scene = parse_swc("# a comment line\r\n"
                                  "  # an indented one\r\n"
                                  "3\t3\t2 0 0\t0.5\t2   # trailing comment\r\n"
                                  "\r\n"
                                  "2 2 1 0 0 0.75 1\r\n"
                                  "   \t \r\n"
                                  "4 4 2 1.5 -3 0.25 3\r\n"
                                  "1 5 0 0 0 1 -1\r\n"
                                  "5 0 1e1 +2 .5 1E-1 1\n",  // a last line without CR, numbers spelt oddly
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 4u);
    // Cones from the parent's radius to the sample's, one tree, one object.
    expect_cone(scene.cylinders[0], {1, 0, 0}, 0.75f, {2, 0, 0}, 0.5f, kBasal);  // sample 3, parent 2
    expect_cone(scene.cylinders[1], {0, 0, 0}, 1, {1, 0, 0}, 0.75f, kAxon);      // sample 2, parent 1
    expect_cone(scene.cylinders[2], {2, 0, 0}, 0.5f, {2, 1.5f, -3}, 0.25f, kApical);
    expect_cone(scene.cylinders[3], {0, 0, 0}, 1, {10, 2, 0.5f}, 0.1f, kOther);
    // Only the cylinders were set.
    const Scene defaults;
    EXPECT_EQ(scene.camera.eye, defaults.camera.eye);
    EXPECT_TRUE(scene.lights.empty());
    EXPECT_EQ(scene.image.width, defaults.image.width);
    expect_renderable(scene);
}

TEST(Swc, ByteOrderMarkAndNoFinalNewlineAreAccepted) {
    const Scene scene = parse_swc("\xEF\xBB\xBF" "1 2 0 0 0 1 -1\n2 2 0 0 1 1 1", "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 1u);
    expect_cone(scene.cylinders[0], {0, 0, 0}, 1, {0, 0, 1}, 1, kAxon);
}

// A ball of the soma's radius at its point; the neurites leave it at their own radii.
TEST(Swc, ASinglePointSomaIsABall) {
    const Scene scene = parse_swc("1 1 1 5 2 2 -1\n"
                                  "2 3 1 10 2 0.5 1\n"
                                  "3 2 1 0 2 0.25 1\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cone(scene.cylinders[0], {1, 5, 2}, 2, {1, 5, 2}, 2, kSoma);
    EXPECT_TRUE(scene.cylinders[0].sphere());
    expect_cone(scene.cylinders[1], {1, 5, 2}, 0.5f, {1, 10, 2}, 0.5f, kBasal);
    expect_cone(scene.cylinders[2], {1, 5, 2}, 0.25f, {1, 0, 2}, 0.25f, kAxon);
    expect_renderable(scene);
    // A ball needs no axis: at the limits, however large or small.
    const Scene far = parse_swc("1 1 0 999999000 0 2000 -1\n2 1 0 1e8 0 1e-3 -1\n", "neuron.swc");
    ASSERT_EQ(far.cylinders.size(), 2u);
    expect_cone(far.cylinders[0], {0, 999999000, 0}, 2000, {0, 999999000, 0}, 2000, kSoma, 0);
    expect_cone(far.cylinders[1], {0, 1e8f, 0}, 1e-3f, {0, 1e8f, 0}, 1e-3f, kSoma, 1);
}

TEST(Swc, ALoneSomaPointOfZeroRadiusGivesNothing) {
    EXPECT_TRUE(parse_swc("1 1 0 0 0 0 -1\n", "neuron.swc").cylinders.empty());
}

TEST(Swc, AThreePointSomaIsABall) {
    // NeuroMorpho's form: the centre, then centre -+ r along y, both children of it, in
    // any order; neurites from the centre, or from a side point.
    const Scene scene = parse_swc("3 1 0 3.02 0 3 1\n"  // within r / 100 of centre + r
                                  "1 1 0 0 0 3 -1\n"
                                  "2 1 0 -3 0 3 1\n"
                                  "4 3 5 0 0 1 1\n"
                                  "5 2 0 -6 0 0.5 2\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cone(scene.cylinders[0], {0, 0, 0}, 3, {0, 0, 0}, 3, kSoma);
    expect_cone(scene.cylinders[1], {0, 0, 0}, 1, {5, 0, 0}, 1, kBasal);
    expect_cone(scene.cylinders[2], {0, -3, 0}, 0.5f, {0, -6, 0}, 0.5f, kAxon);
    expect_renderable(scene);
    // A side point off by more than r / 100, or off the y axis: a contour, drawn as a tube.
    for (const char *side : {"2 1 0 -2.9 0 3 1\n", "2 1 0.1 -3 0 3 1\n"}) {
        const Scene tube = parse_swc(std::string("1 1 0 0 0 3 -1\n") + side + "3 1 0 3 0 3 1\n", "neuron.swc");
        ASSERT_EQ(tube.cylinders.size(), 2u) << side;
        EXPECT_EQ(tube.cylinders[0].base, vec3(0, 0, 0)) << side;
        EXPECT_FALSE(tube.cylinders[0].sphere()) << side;
        expect_cone(tube.cylinders[1], {0, 0, 0}, 3, {0, 3, 0}, 3, kSoma);
    }
    // Nor is it three points when a side point has a soma sample below it.
    const Scene longer = parse_swc("1 1 0 0 0 3 -1\n2 1 0 -3 0 3 1\n3 1 0 3 0 3 1\n4 1 0 6 0 2 3\n", "neuron.swc");
    ASSERT_EQ(longer.cylinders.size(), 3u);
    expect_cone(longer.cylinders[2], {0, 3, 0}, 3, {0, 6, 0}, 2, kSoma);
}

TEST(Swc, ASomaChainStaysAChain) {
    const Scene scene = parse_swc("10 1 0 0 0 4 -1\n"
                                  "11 1 0 2 0 5 10\n"
                                  "12 1 0 4 1 3 11\n"
                                  "13 4 0 9 1 1 12\n",
                                  "neuron.swc");
    // A contour of several soma samples: a tube of cones with their radii.
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cone(scene.cylinders[0], {0, 0, 0}, 4, {0, 2, 0}, 5, kSoma);
    expect_cone(scene.cylinders[1], {0, 2, 0}, 5, {0, 4, 1}, 3, kSoma);
    expect_cone(scene.cylinders[2], {0, 4, 1}, 1, {0, 9, 1}, 1, kApical);
}

TEST(Swc, ZeroLengthLinksAndLinksOfNoRadiusAreSkipped) {
    const Scene scene = parse_swc("1 2 0 0 0 1 -1\n"
                                  "2 2 0 0 0 1 1\n"       // at its parent's point: skipped
                                  "3 2 0 0 1 1 2\n"       // from that point on, as usual
                                  "4 3 0 0 1.0 0.5 3\n"   // zero length again, spelt otherwise
                                  "5 3 0 0 2 0 4\n"       // zero radius: a cone to a point
                                  "6 3 0 0 3 0.5 5\n"     // and from it
                                  "8 3 0 0 4 0 5\n"       // zero radius at both ends: skipped
                                  "7 3 0 0 1e-50 1 1\n",  // as floats at its parent's point
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cone(scene.cylinders[0], {0, 0, 0}, 1, {0, 0, 1}, 1, kAxon);
    expect_cone(scene.cylinders[1], {0, 0, 1}, 0.5f, {0, 0, 2}, 0, kBasal);
    expect_cone(scene.cylinders[2], {0, 0, 2}, 0, {0, 0, 3}, 0.5f, kBasal);
    expect_renderable(scene);
}

TEST(Swc, AnyNegativeParentIsARootAndSeveralTreesAreFine) {
    const Scene scene = parse_swc("1 2 0 0 0 1 -1\n2 2 1 0 0 1 1\n"
                                  "7 3 5 0 0 1 -2\n8 3 6 0 0 1 7\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cone(scene.cylinders[1], {5, 0, 0}, 1, {6, 0, 0}, 1, kBasal, 1);
}

// Each tree is one object, numbered from 0 in the order its first piece is drawn.
TEST(Swc, TreesAreObjectsNumberedAsFirstDrawn) {
    const Scene scene = parse_swc("8 3 6 0 0 1 7\n2 2 1 0 0 1 1\n1 1 0 0 0 2 -1\n7 3 5 0 0 1 -1\n9 3 7 0 0 1 8\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 4u);
    std::vector<std::uint32_t> objects;
    for (const CylinderDesc &c : scene.cylinders) objects.push_back(c.object);
    EXPECT_EQ(objects, (std::vector<std::uint32_t>{0, 1, 1, 0}));
    expect_cone(scene.cylinders[2], {0, 0, 0}, 2, {0, 0, 0}, 2, kSoma, 1);  // the soma, in its tree
}

TEST(Swc, IndexZeroAndSparseIndicesAreFine) {
    const Scene scene = parse_swc("0 2 0 0 0 1 -1\n9000000000 2 1 0 0 1 0\n5 2 2 0 0 1 9000000000\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cone(scene.cylinders[1], {1, 0, 0}, 1, {2, 0, 0}, 1, kAxon);
}

TEST(Swc, EmptyOrCommentOnlyFilesHaveNoCylinders) {
    EXPECT_TRUE(parse_swc("", "neuron.swc").cylinders.empty());
    EXPECT_TRUE(parse_swc("# only\n\n  # comments\r\n", "neuron.swc").cylinders.empty());
    EXPECT_TRUE(parse_swc("1 2 0 0 0 1 -1\n", "neuron.swc").cylinders.empty());  // a root alone, not a soma
}

TEST(Swc, ValuesAtTheLimitsAreAccepted) {
    const Scene scene = parse_swc("1 2 -1e9 1e9 0 1 -1\n2 2 1e9 -1e9 1000000010 1e9 1\n", "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 1u);
    expect_cone(scene.cylinders[0], {-1e9f, 1e9f, 0}, 1, {1e9f, -1e9f, 1e9f}, 1e9f, kAxon);
    expect_renderable(scene);
}

TEST(Swc, ErrorsNameTheFileLineFieldAndValue) {
    const char *ok = "1 1 0 0 0 1 -1\n";
    const std::pair<std::string, std::string> cases[] = {
        {std::string(ok) + "# x\n2 3 0 1 0 1 77\n",
         "neuron.swc: line 3: parent must be the index of a sample in the file (or -1 for a root), got 77"},
        {std::string(ok) + "2 3 0 1 0 -1 1\n", "neuron.swc: line 2: radius must be >= 0, got -1"},
        {std::string(ok) + "2 3 0 1 0 -1e-50 1\n", "neuron.swc: line 2: radius must be >= 0, got -1e-50"},
        {std::string(ok) + "2 3 0 1 0 2e9 1\n", "neuron.swc: line 2: radius must be <= 1e9, got 2e9"},
        {std::string(ok) + "2 3 0 1 0\n",
         "neuron.swc: line 2: radius is missing: a sample has 7 fields (index type x y z radius parent), got 5"},
        {std::string(ok) + "2 3 0 1 0 1 1 # 9\n2 3 0 1 0 1 1 9\n",
         "neuron.swc: line 3: an 8th field follows parent (a sample has 7), got 9"},
        {std::string(ok) + "2 3 0 abc 0 1 1\n", "neuron.swc: line 2: y must be a number, got abc"},
        {std::string(ok) + "2 3 0 1,5 0 1 1\n", "neuron.swc: line 2: y must be a number, got \"1,5\""},
        {std::string(ok) + "2 3 0x1 0 0 1 1\n", "neuron.swc: line 2: x must be a number, got 0x1"},
        {std::string(ok) + "2 3 nan 0 0 1 1\n", "neuron.swc: line 2: x must be a finite number, got nan"},
        {std::string(ok) + "2 3 0 0 -inf 1 1\n", "neuron.swc: line 2: z must be a finite number, got -inf"},
        {std::string(ok) + "2 3 0 0 0 Infinity 1\n", "neuron.swc: line 2: radius must be a finite number, got Infinity"},
        {std::string(ok) + "2 3 0 0 1e400 1 1\n", "neuron.swc: line 2: z must be between -1e9 and 1e9, got 1e400"},
        {std::string(ok) + "2 3 2e9 0 0 1 1\n", "neuron.swc: line 2: x must be between -1e9 and 1e9, got 2e9"},
        {std::string(ok) + "-2 3 0 0 0 1 1\n", "neuron.swc: line 2: index must be a non-negative integer, got -2"},
        {std::string(ok) + "2.0 3 0 0 0 1 1\n", "neuron.swc: line 2: index must be a non-negative integer, got 2.0"},
        {std::string(ok) + "99999999999999999999 3 0 0 0 1 1\n",
         "neuron.swc: line 2: index must be a non-negative integer, got 99999999999999999999"},
        {std::string(ok) + "2 -3 0 0 0 1 1\n", "neuron.swc: line 2: type must be a non-negative integer, got -3"},
        {std::string(ok) + "2 3 0 0 0 1 one\n", "neuron.swc: line 2: parent must be an integer (-1 for a root), got one"},
        {std::string(ok) + "2 3 0 0 0 1 1.0\n", "neuron.swc: line 2: parent must be an integer (-1 for a root), got 1.0"},
        {std::string(ok) + "2 3 0 0\x01 0 1 1\n", "neuron.swc: line 2: y must be a number, got \"0\\x01\""},
        {"1 1 0 0 0 1 -1\r\r\n", "neuron.swc: line 1: parent must be an integer (-1 for a root), got \"-1\\r\""},
        // Commas between the fields (a decimal comma is above).
        {"# from a spreadsheet\n1,1,0,0,0,1,-1\n",
         "neuron.swc: line 2: fields are separated by spaces or tabs, not commas (index type x y z radius parent), "
         "got \"1,1,0,0,0,1,-1\""},
        {std::string(ok) + "2, 3, 0, 1, 0, 1, 1\n",
         "neuron.swc: line 2: fields are separated by spaces or tabs, not commas (index type x y z radius parent), "
         "got \"2, 3, 0, 1, 0, 1, 1\""},
    };
    for (const auto &[text, message] : cases) EXPECT_EQ(swc_error(text), message) << text;
}

TEST(Swc, DuplicateIndicesNameBothLines) {
    EXPECT_EQ(swc_error("1 1 0 0 0 1 -1\n2 3 0 1 0 1 1\n# c\n2 3 0 2 0 1 1\n"),
              "neuron.swc: line 4: index must differ from every other sample's (line 2 has it too), got 2");
    // The repeat that comes first in the file is the one named, whatever the indices.
    EXPECT_EQ(swc_error("9 1 0 0 0 1 -1\n5 3 0 1 0 1 9\n9 3 0 2 0 1 5\n5 3 0 2 0 1 9\n9 2 0 0 0 1 5\n"),
              "neuron.swc: line 3: index must differ from every other sample's (line 1 has it too), got 9");
}

TEST(Swc, CyclesAreFoundAndNamed) {
    EXPECT_EQ(swc_error("1 3 0 0 0 1 1\n"),
              "neuron.swc: line 1: parent closes a cycle of 1 samples with no root (lines 1 -> 1), got 1");
    EXPECT_EQ(swc_error("1 1 0 0 0 1 -1\n2 3 0 1 0 1 1\n"
                        "5 3 0 3 0 1 4\n3 3 0 2 0 1 5\n4 3 0 3 0 1 3\n6 3 0 4 0 1 5\n"),
              "neuron.swc: line 3: parent closes a cycle of 3 samples with no root (lines 3 -> 5 -> 4 -> 3), got 4");
}

TEST(Swc, ErrorsComeInOrderLineRulesThenDuplicatesThenParentsThenCycles) {
    // A cycle, a missing parent, a duplicate, a bad field: the bad field first ...
    const std::string base = "1 3 0 0 0 1 1\n2 3 0 0 0 1 99\n3 3 0 0 0 1 -1\n3 3 0 0 1 1 -1\n";
    EXPECT_EQ(swc_error(base + "4 3 0 0 0 x -1\n"), "neuron.swc: line 5: radius must be a number, got x");
    EXPECT_EQ(swc_error(base), "neuron.swc: line 4: index must differ from every other sample's (line 3 has it too), got 3");
    EXPECT_EQ(swc_error("1 3 0 0 0 1 1\n2 3 0 0 0 1 99\n"),
              "neuron.swc: line 2: parent must be the index of a sample in the file (or -1 for a root), got 99");
}

// A long chain: neither a deep recursion nor quadratic time, for the links or the cycle.
std::string chain(std::size_t n, bool closed) {
    std::string text;
    text.reserve(n * 40);
    char line[96];
    for (std::size_t i = 1; i <= n; ++i) {
        const long parent = i == 1 ? (closed ? long(n) : -1L) : long(i - 1);
        std::snprintf(line, sizeof line, "%zu %d %.3f %.3f %.3f 0.5 %ld\n", i, int(i % 5), i * 0.5, (i % 7) * 0.25,
                      (i % 11) * 0.125, parent);
        text += line;
    }
    return text;
}

// At scale (the speed is bench/import_bench.cpp's to measure): a million samples in
// any order, and a cycle through all of them named in a few lines.
TEST(Swc, MillionShuffledSamplesAndALongCycleIsNamedShortly) {
    std::string text = chain(1000000, false);
    // Shuffled, so that no lookup is helped by the order.
    std::vector<std::string_view> lines;
    for (std::size_t pos = 0; pos < text.size();) {
        const std::size_t end = text.find('\n', pos);
        lines.push_back(std::string_view(text).substr(pos, end + 1 - pos));
        pos = end + 1;
    }
    std::shuffle(lines.begin(), lines.end(), std::mt19937(7));
    std::string shuffled;
    shuffled.reserve(text.size());
    for (std::string_view line : lines) shuffled += line;
    const Scene scene = parse_swc(shuffled, "big.swc");
    // 999999 links, and the root, a type-1 sample with no soma below it, as a soma.
    EXPECT_EQ(scene.cylinders.size(), 1000000u);

    const std::string message = swc_error(chain(1000000, true));
    EXPECT_EQ(message, "neuron.swc: line 1: parent closes a cycle of 1000000 samples with no root "
                       "(lines 1 -> 1000000 -> 999999 -> 999998 -> 999997 -> 999996 -> ...), got 1000000");
}

// ---- CSV ----------------------------------------------------------------------

const vec3 kDefaultColor = CylinderDesc{}.color;

TEST(Csv, RequiredColumnsGiveCylindersWithTheDefaults) {
    const Scene scene = parse_csv("x0,y0,z0,x1,y1,z1,radius\n0,0,0,0,1,0,0.5\n1,2,3,4,5,6,2\n", "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 1, 0}, 0.5f, kDefaultColor, true);
    expect_cylinder(scene.cylinders[1], {1, 2, 3}, {4, 5, 6}, 2, kDefaultColor, true);
    const Scene defaults;
    EXPECT_EQ(scene.camera.eye, defaults.camera.eye);
    EXPECT_TRUE(scene.lights.empty());
    expect_renderable(scene);
}

TEST(Csv, ColumnsInAnyOrderCaseAndSpacesAside) {
    const Scene scene = parse_csv(" Radius ,caps,B,z1,y1,x1 , g,R,z0,y0,X0\n"
                                  "0.25,0,1,3,2,1,0.5,0.125,-3,-2,-1\n"
                                  "1e-3 , true , 0 ,0,0,1,1,0,0,0,0\n"
                                  "1,FALSE,0,0,0,1,1,0,0,0,0\n",
                                  "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cylinder(scene.cylinders[0], {-1, -2, -3}, {1, 2, 3}, 0.25f, {0.125f, 0.5f, 1}, false);
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {1, 0, 0}, 1e-3f, {0, 1, 0}, true);
    expect_cylinder(scene.cylinders[2], {0, 0, 0}, {1, 0, 0}, 1, {0, 1, 0}, false);
}

TEST(Csv, QuotedFieldsWithEscapesAndNewlines) {
    // The unnamed (ignored) column holds quotes, commas and a newline; numbers and
    // names may be quoted, with spaces inside or around the quotes.
    const std::string text = "\"x0\",y0,z0,x1,y1,z1, \"radius\" ,\n"
                             "\"1\",2,3,4,5,6,\" 0.5 \",\"a \"\"b\"\", c\nd\"\n"
                             "0,0,0,1,1,1,2,\"\"\n";
    const Scene scene = parse_csv(text, "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {1, 2, 3}, {4, 5, 6}, 0.5f, kDefaultColor);
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {1, 1, 1}, 2, kDefaultColor);
    // The row after the quoted newline starts on line 4.
    EXPECT_EQ(csv_error(text + "0,0,0,1,1,1,-2,x\n"), "pipes.csv: row 3 (line 5), column radius: must be > 0, got -2");
    EXPECT_EQ(csv_error("x0,y0,z0,x1,y1,z1,radius\n\"1\"\"\",0,0,1,1,1,1\n"),
              "pipes.csv: row 1 (line 2), column x0: must be a number, got \"1\\\"\"");
}

TEST(Csv, ByteOrderMarkCrlfAndBlankLinesAreAccepted) {
    const Scene scene = parse_csv("\xEF\xBB\xBF" "x0,y0,z0,x1,y1,z1,radius,caps\r\n"
                                  "0,0,0,0,0,1,1,0\r\n"
                                  "\r\n"
                                  "  \t\r\n"
                                  "0,0,0,0,0,2,1,\"1\"\r\n"
                                  "\r\n",
                                  "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 0, 1}, 1, kDefaultColor, false);
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {0, 0, 2}, 1, kDefaultColor, true);
    // Blank lines count as lines in messages.
    EXPECT_EQ(csv_error("x0,y0,z0,x1,y1,z1,radius\r\n\r\n0,0,0,0,0,1,0\r\n"),
              "pipes.csv: row 1 (line 3), column radius: must be > 0, got 0");
}

TEST(Csv, PandasIndexColumnAndOtherUnnamedColumnsAreIgnored) {
    const Scene scene = parse_csv(",x0,y0,z0,x1,y1,z1,radius,\"\"\n0,0,0,0,1,0,0,0.5,junk\n1,0,0,0,2,0,0,0.25,\n",
                                  "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {2, 0, 0}, 0.25f, kDefaultColor);
}

TEST(Csv, AHeaderAloneIsAnEmptyScene) {
    EXPECT_TRUE(parse_csv("x0,y0,z0,x1,y1,z1,radius", "pipes.csv").cylinders.empty());
    EXPECT_TRUE(parse_csv("x0,y0,z0,x1,y1,z1,radius\r\n\r\n", "pipes.csv").cylinders.empty());
}

TEST(Csv, ValuesAtTheLimitsAreAccepted) {
    const Scene scene = parse_csv("x0,y0,z0,x1,y1,z1,radius,r,g,b\n-1e9,1e9,0,1e9,-1e9,1000000010,1e9,0,1,1\n"
                                  "0,0,0,1e-45,0,0,1e-45,1,0,0\n",
                                  "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {-1e9f, 1e9f, 0}, {1e9f, -1e9f, 1e9f}, 1e9f, {0, 1, 1});
    expect_renderable(scene);
}

// radius0 and radius1 make a cone; caps may be round, and round ends at one point a ball.
TEST(Csv, ConeRadiiAndRoundCaps) {
    const Scene scene = parse_csv("caps,x0,y0,z0,x1,y1,z1,radius0,radius1\n"
                                  "round,0,0,0,0,1,0,0.5,0.25\n"
                                  "flat,0,0,0,1,0,0,0,1\n"
                                  "NONE,0,0,0,1,0,0,1,1\n"
                                  "Round,2,2,2,2,2,2,0.5,0.5\n"
                                  "TRUE,0,0,0,1,0,0,2,1e-3\n",
                                  "pipes.csv");
    ASSERT_EQ(scene.cylinders.size(), 5u);
    const Ends round{End::round, End::round};
    const std::tuple<vec3, vec3, float, float, Ends> expected[] = {{{0, 0, 0}, {0, 1, 0}, 0.5f, 0.25f, round},
                                                                   {{0, 0, 0}, {1, 0, 0}, 0, 1, kCapped},
                                                                   {{0, 0, 0}, {1, 0, 0}, 1, 1, kOpen},
                                                                   {{2, 2, 2}, {2, 2, 2}, 0.5f, 0.5f, round},
                                                                   {{0, 0, 0}, {1, 0, 0}, 2, 1e-3f, kCapped}};
    for (std::size_t i = 0; i < 5; ++i) {
        const auto &[base, top, r0, r1, ends] = expected[i];
        const CylinderDesc &c = scene.cylinders[i];
        EXPECT_EQ(c.base, base) << i;
        EXPECT_EQ(c.top, top) << i;
        EXPECT_EQ(c.radius, r0) << i;
        EXPECT_EQ(c.radius_at_top(), r1) << i;
        EXPECT_EQ(c.top_radius, r1 == r0 ? -1.0f : r1) << i;  // equal radii: a cylinder's, as written back
        EXPECT_EQ(c.ends, ends) << i;
        EXPECT_EQ(c.object, kOwnObject) << i;
        EXPECT_EQ(c.color, kDefaultColor) << i;
    }
    EXPECT_TRUE(scene.cylinders[3].sphere());
    expect_renderable(scene);
    // With one radius, a round row at one point is a ball of it.
    const Scene ball = parse_csv("x0,y0,z0,x1,y1,z1,radius,caps\n1,1,1,1,1,1,2,round\n", "pipes.csv");
    ASSERT_EQ(ball.cylinders.size(), 1u);
    EXPECT_EQ(ball.cylinders[0].radius, 2.0f);
    EXPECT_EQ(ball.cylinders[0].top_radius, -1.0f);
    EXPECT_EQ(ball.cylinders[0].ends, round);
    // Written back and read again as a scene file: the same cylinders, to the bit.
    const Scene again = parse_scene(scene_json(scene), "again.json");
    ASSERT_EQ(again.cylinders.size(), 5u);
    for (std::size_t i = 0; i < 5; ++i) {
        EXPECT_EQ(again.cylinders[i].radius, scene.cylinders[i].radius) << i;
        EXPECT_EQ(again.cylinders[i].top_radius, scene.cylinders[i].top_radius) << i;
        EXPECT_EQ(again.cylinders[i].ends, scene.cylinders[i].ends) << i;
    }
}

TEST(Csv, HeaderErrorsNameTheColumns) {
    const std::pair<std::string, std::string> cases[] = {
        {"", "pipes.csv: line 1: the header row is missing (the file is empty)"},
        {"\r\n \n", "pipes.csv: line 1: the header row is missing (the file is empty)"},
        {"x0,y0,z0,x1,y1,z1,radius,colour, id\n",
         "pipes.csv: header (line 1): unknown columns colour, id (known: x0, y0, z0, x1, y1, z1, radius, radius0, "
         "radius1, r, g, b, caps; a column with an empty name is ignored)"},
        {"x0,y0,z0,x1,y1,z1,radius,\"my col\"\n",
         "pipes.csv: header (line 1): unknown column \"my col\" (known: x0, y0, z0, x1, y1, z1, radius, radius0, "
         "radius1, r, g, b, caps; a column with an empty name is ignored)"},
        {"x0,y0,z0,x1,y1,z1,radius,X0\n", "pipes.csv: header (line 1): column x0 appears twice (fields 1 and 8)"},
        // A spreadsheet's export where the decimal mark is a comma.
        {"x0;y0;z0;x1;y1;z1;radius\n0;0;0;0;1;0;0,5\n",
         "pipes.csv: header (line 1): columns are separated by commas, not semicolons (export the table with commas "
         "between fields and points in numbers), got x0;y0;z0;x1;y1;z1;radius"},
        {"\nx0,y0,x1,y1,z1\n", "pipes.csv: header (line 2): required column missing: z0, radius"},
        {"x0,y0,z0,x1,y1,z1,radius,r,b\n",
         "pipes.csv: header (line 1): columns r, g and b come together or not at all: g missing"},
        {"x0,y0,z0,x1,y1,z1,radius,r\n",
         "pipes.csv: header (line 1): columns r, g and b come together or not at all: g, b missing"},
        {"x0,y0,z0,x1,y1,z1,radius0\n",
         "pipes.csv: header (line 1): columns radius0 and radius1 come together or not at all: radius1 missing"},
        {"x0,y0,z0,x1,y1,z1,RADIUS1\n",
         "pipes.csv: header (line 1): columns radius0 and radius1 come together or not at all: radius0 missing"},
        {"x0,y0,z0,x1,y1,z1,radius1,radius,radius0\n",
         "pipes.csv: header (line 1): columns radius0 and radius1 replace column radius: give one or the other"},
        {"x0,y0,z0,x1,y1,z1,radius0,radius0\n",
         "pipes.csv: header (line 1): column radius0 appears twice (fields 7 and 8)"},
        {"x0,\"y0\n", "pipes.csv: line 1: a quoted field opened here is not closed by the end of the file"},
        {"x0,\"y0\"z0\n", "pipes.csv: line 1: a quoted field must end at its closing quote, got z0 after it"},
    };
    for (const auto &[text, message] : cases) EXPECT_EQ(csv_error(text), message) << text;
    std::string wide = "x0,y0,z0,x1,y1,z1,radius";
    for (int i = 0; i < 1000; ++i) wide += ",";
    EXPECT_EQ(csv_error(wide), "pipes.csv: header (line 1): has more than 1000 columns, got 1007");
}

TEST(Csv, RowErrorsNameTheRowLineColumnAndValue) {
    const std::string header = "x0,y0,z0,x1,y1,z1,radius,r,g,b,caps\n";
    const std::string ok = "0,0,0,0,1,0,1,0,0,0,1\n";
    const std::string rows = ok + ok + ok + ok;
    const std::pair<std::string, std::string> cases[] = {
        {rows + "0,0,0,0,1,0,-1,0,0,0,1\n", "pipes.csv: row 5 (line 6), column radius: must be > 0, got -1"},
        {ok + "0,0,0,0,1,0,0,0,0,0,1\n", "pipes.csv: row 2 (line 3), column radius: must be > 0, got 0"},
        {ok + "0,0,0,0,1,0,1e-50,0,0,0,1\n", "pipes.csv: row 2 (line 3), column radius: must be > 0, got 1e-50"},
        {ok + "0,0,0,0,1,0,2e9,0,0,0,1\n", "pipes.csv: row 2 (line 3), column radius: must be <= 1e9, got 2e9"},
        {ok + "0,0,0,0,1,0,1,0,0,0\n",
         "pipes.csv: row 2 (line 3), column caps: is missing (the row has 10 fields, the header 11)"},
        {ok + "0,0,0,0,1,0,1,0,0,0,1,\n",
         "pipes.csv: row 2 (line 3), field 12: is beyond the header's 11 columns (the row has 12), got \"\""},
        {ok + "0,0,0,0,1,0,1,0,0,0,1,7,8\n",
         "pipes.csv: row 2 (line 3), field 12: is beyond the header's 11 columns (the row has 13), got 7"},
        {"0,,0,0,1,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), column y0: must be a number, got \"\""},
        {"0,0,0,0,1,0,1,0,0,0,1 0\n",
         "pipes.csv: row 1 (line 2), column caps: must be 0, 1, true, false, flat, round or none, got \"1 0\""},
        {"0,0,0,0,1,0,1,0,0,0,yes\n",
         "pipes.csv: row 1 (line 2), column caps: must be 0, 1, true, false, flat, round or none, got yes"},
        {"0,0,0,0,1,0,1,0,2e6,0,1\n", "pipes.csv: row 1 (line 2), column g: must be <= 1e6, got 2e6"},
        {"0,0,0,0,1,0,1,0,0,-0.1,1\n", "pipes.csv: row 1 (line 2), column b: must be >= 0, got -0.1"},
        {"0,0,0,0,1,0,1,nan,0,0,1\n", "pipes.csv: row 1 (line 2), column r: must be a finite number, got nan"},
        {"0,0,inf,0,1,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), column z0: must be a finite number, got inf"},
        {"0,0,0,0,1,0,1,0,0,0,1\n\"1,5\",0,0,0,1,0,1,0,0,0,1\n",
         "pipes.csv: row 2 (line 3), column x0: must be a number, got \"1,5\""},
        {"0,0,0,-2e9,1,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), column x1: must be between -1e9 and 1e9, got -2e9"},
        {"1,2,3,1,2,3,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), columns x1, y1, z1: must differ from x0, y0, z0 "
                                     "(as floats) unless caps is round, got 1, 2, 3"},
        {"0,1e-50,0,0,0,0,1,0,0,0,none\n", "pipes.csv: row 1 (line 2), columns x1, y1, z1: must differ from x0, y0, "
                                           "z0 (as floats) unless caps is round, got 0, 0, 0"},
    };
    for (const auto &[text, message] : cases) EXPECT_EQ(csv_error(header + text), message) << text;
    const std::string cones = "x0,y0,z0,x1,y1,z1,radius0,radius1,caps\n";
    const std::pair<std::string, std::string> cone_cases[] = {
        {"0,0,0,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), columns radius0, radius1: must not both be 0, got 0, 0"},
        {"0,0,0,0,1,0,-1,1,1\n", "pipes.csv: row 1 (line 2), column radius0: must be >= 0, got -1"},
        {"0,0,0,0,1,0,1,2e9,1\n", "pipes.csv: row 1 (line 2), column radius1: must be <= 1e9, got 2e9"},
        {"0,0,0,0,0,0,1,2,round\n", "pipes.csv: row 1 (line 2), columns radius0, radius1: must equal the base "
                                    "radius for a sphere (base = top), got 1, 2"},
    };
    for (const auto &[text, message] : cone_cases) EXPECT_EQ(csv_error(cones + text), message) << text;
    // A missing field of an unnamed column.
    EXPECT_EQ(csv_error("x0,y0,z0,x1,y1,z1,radius,\n0,0,0,1,0,0,1\n"),
              "pipes.csv: row 1 (line 2), field 8 (unnamed): is missing (the row has 7 fields, the header 8)");
}

// At scale; the speed is bench/import_bench.cpp's to measure.
TEST(Csv, MillionRowsAreRead) {
    std::string text = "x0,y0,z0,x1,y1,z1,radius,r,g,b,caps\n";
    char row[160];
    for (int i = 0; i < 1000000; ++i) {
        std::snprintf(row, sizeof row, "%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,0.05,0.5,0.25,1,%d\n", i * 0.001, i * 0.002,
                      -i * 0.003, i * 0.001 + 1, i * 0.002, -i * 0.003, i % 2);
        text += row;
    }
    const Scene scene = parse_csv(text, "big.csv");
    ASSERT_EQ(scene.cylinders.size(), 1000000u);
    EXPECT_EQ(scene.cylinders[999999].ends, kCapped);
    EXPECT_EQ(scene.cylinders[999998].ends, kOpen);
}

// ---- Files --------------------------------------------------------------------

std::filesystem::path temporary(const char *name, const std::string &text) {
    const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

TEST(LoadImported, FilesAreReadAndNamedInMessages) {
    const std::filesystem::path swc = temporary("cylcast_import_test.swc", "1 2 0 0 0 1 -1\n2 2 0 1 0 1 1\n");
    EXPECT_EQ(load_swc(swc).cylinders.size(), 1u);
    const std::filesystem::path bad_swc = temporary("cylcast_import_bad.swc", "1 2 0 0 0 1 5\n");
    EXPECT_EQ(error_of([](std::string_view, const char *) { load_swc(std::filesystem::temp_directory_path() / "cylcast_import_bad.swc"); },
                       "", ""),
              bad_swc.string() + ": line 1: parent must be the index of a sample in the file (or -1 for a root), got 5");
    const std::filesystem::path csv = temporary("cylcast_import_test.csv", "x0,y0,z0,x1,y1,z1,radius\n0,0,0,1,0,0,1\n");
    EXPECT_EQ(load_csv(csv).cylinders.size(), 1u);
    EXPECT_EQ(error_of([](std::string_view, const char *) { load_csv("/nonexistent-cylcast-dir/pipes.csv"); }, "", ""),
              "/nonexistent-cylcast-dir/pipes.csv: cannot open: No such file or directory");
    EXPECT_EQ(error_of([](std::string_view, const char *) { load_swc("/nonexistent-cylcast-dir/n.swc"); }, "", ""),
              "/nonexistent-cylcast-dir/n.swc: cannot open: No such file or directory");
    std::filesystem::remove(swc);
    std::filesystem::remove(bad_swc);
    std::filesystem::remove(csv);
}

TEST(LoadImported, TheSampleScenesLoadWithEveryKindOfPart) {
    const Scene neuron = load_swc(std::filesystem::path(CYLCAST_SOURCE_DIR) / "scenes/neuron.swc");
    for (vec3 color : {kSoma, kAxon, kBasal, kApical})
        EXPECT_TRUE(std::any_of(neuron.cylinders.begin(), neuron.cylinders.end(),
                                [&](const CylinderDesc &c) { return c.color == color; }));
    expect_renderable(neuron);
    const Scene pipes = load_csv(std::filesystem::path(CYLCAST_SOURCE_DIR) / "scenes/pipes.csv");
    EXPECT_GE(pipes.cylinders.size(), 10u);
    EXPECT_TRUE(std::any_of(pipes.cylinders.begin(), pipes.cylinders.end(), [](const CylinderDesc &c) { return c.ends == kOpen; }));
    expect_renderable(pipes);
}

// --- Formats by extension (import/formats.h) -----------------------------------------

std::string upper(std::string_view text) {
    std::string result(text);
    for (char &c : result) c = char(std::toupper(static_cast<unsigned char>(c)));
    return result;
}

// The message load_molecule gives a name, or "" when it takes the name for a molecule's
// (and then fails to open it, as none of these files exists).
std::string molecule_name_error(const std::string &name) {
    try {
        load_molecule("/nonexistent-cylcast/" + name, {});
    } catch (const InputError &error) {
        const std::string message = error.what();
        return message.find(": cannot open: ") != std::string::npos ? "" : message;
    }
    ADD_FAILURE() << name << " was read";
    return "";
}

TEST(InputFormat, EachExtensionOfTheTableInAnyCaseAndWithGzWhereAllowed) {
    for (const Extension &e : kExtensions) {
        // A name with no extension of its own gets none.
        const std::string stem = e.spelling.empty() ? "a" : "a.b";
        for (bool capitals : {false, true}) {
            const std::string name = capitals ? upper(stem + std::string(e.spelling)) : stem + std::string(e.spelling);
            EXPECT_EQ(input_format(name), e.format) << name;
            const std::string gz = name + (capitals ? ".GZ" : ".gz");
            if (e.gzip) {
                EXPECT_EQ(input_format(gz), e.format) << gz;
            } else {
                EXPECT_THROW(input_format(gz), InputError) << gz;
            }
        }
    }
}

TEST(InputFormat, AnUnknownExtensionIsToldEveryExtensionOfTheTable) {
    std::string message;
    try {
        input_format("molecule.XYZ");
    } catch (const InputError &error) {
        message = error.what();
    }
    EXPECT_EQ(message, "molecule.XYZ: unknown kind of file '.xyz' (known: .json, .pdb, .ent, .cif, .mmcif, each of the "
                       "molecules also .gz, .swc, .csv, .h5, .hdf5, .tck, .trk)");
    const std::string known = message.substr(message.find("(known: "));
    for (const Extension &e : kExtensions) {
        if (e.spelling.empty()) continue;
        // Appended, not " " + ...: gcc 12 warns of an overlap there that is none.
        const std::string spelled = std::string(" ").append(e.spelling);
        const bool listed = known.find(spelled + ",") != std::string::npos || known.find(spelled + ")") != std::string::npos;
        EXPECT_TRUE(listed) << e.spelling;
    }
    EXPECT_EQ(molecule_extensions(), ".pdb, .ent, .cif or .mmcif");
}

// docs/importers.md's table of extensions, a row a format: each extension of the table in
// its row, with "each also `.gz`" where .gz may follow.
TEST(InputFormat, TheImportersPageNamesEveryExtension) {
    std::ifstream in(std::filesystem::path(CYLCAST_SOURCE_DIR) / "docs/importers.md");
    ASSERT_TRUE(in);
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);)
        if (line.starts_with("| `")) rows.push_back(line);
    for (const Extension &e : kExtensions) {
        if (e.spelling.empty()) continue;
        const auto row = std::find_if(rows.begin(), rows.end(), [&](const std::string &r) {
            return r.find(std::string("`").append(e.spelling).append("`")) != std::string::npos;
        });
        ASSERT_NE(row, rows.end()) << e.spelling;
        EXPECT_EQ(row->find("each also `.gz`") != std::string::npos, e.gzip) << *row;
    }
}

// The molecule importer reads the names that the command line sends it, and no other.
TEST(InputFormat, TheMoleculeImporterTakesTheNamesInputFormatCallsMolecules) {
    const std::string refused = "not a known molecule file name: use .pdb, .ent, .cif or .mmcif, each optionally with .gz";
    for (const char *name : {"a.pdb", "a.ENT.gz", "b.x.cif", "c.MmCif.Gz", "a.json", "a.csv", "a.swc", "a.swc.gz", "noext",
                             "a.gz", "a.pdb.gz.gz", "a.xyz", ".pdb"}) {
        bool molecule = false;
        try {
            const InputFormat format = input_format(name);
            molecule = format == InputFormat::pdb || format == InputFormat::mmcif;
        } catch (const InputError &) {
        }
        const std::string error = molecule_name_error(name);
        EXPECT_EQ(error.empty(), molecule) << name << ": " << error;
        if (!molecule) {
            EXPECT_EQ(error, "/nonexistent-cylcast/" + std::string(name) + ": " + refused);
        }
    }
}

// --- The HDF5 table (import/hdf5.h, scene/hdf5_table.h) --------------------------------

std::filesystem::path scratch(const std::string &name) {
    return std::filesystem::temp_directory_path() / ("cylcast_import_" + std::to_string(::getpid()) + "_" + name);
}

// A table written with HDF5's C API: each dataset of `shape` holding `values`
// converted from double to `file_type`.
struct RawDataset {
    std::string name;
    std::vector<hsize_t> shape;
    std::vector<double> values;
    hid_t file_type = H5T_IEEE_F64LE;
};

std::filesystem::path write_raw(const std::string &name, const std::vector<RawDataset> &sets) {
    const std::filesystem::path path = scratch(name);
    hdf5::silence_errors();
    const hdf5::File file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    EXPECT_TRUE(file.valid());
    for (const RawDataset &d : sets) {
        const hdf5::Dataspace space(H5Screate_simple(int(d.shape.size()), d.shape.data(), nullptr));
        const hdf5::Dataset set(H5Dcreate2(file.get(), d.name.c_str(), d.file_type, space.get(), H5P_DEFAULT,
                                           H5P_DEFAULT, H5P_DEFAULT));
        EXPECT_TRUE(set.valid()) << d.name;
        if (!d.values.empty()) {
            EXPECT_GE(H5Dwrite(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()), 0);
        }
    }
    return path;
}

std::string hdf5_error(const std::filesystem::path &path) {
    try {
        load_hdf5(path);
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError for " << path;
    return "";
}

// Two cylinders: base, top and radius, in float64.
std::vector<RawDataset> two_rows() {
    return {{"base", {2, 3}, {0, 0, 0, 1, 1, 1}}, {"top", {2, 3}, {0, 0, 1, 1, 1, 2}}, {"radius", {2}, {0.5, 0.25}}};
}

TEST(Hdf5, Float64TablesAreReadWithTheDefaults) {
    std::vector<RawDataset> sets = two_rows();
    sets.push_back({"caps", {2}, {0, 3}, H5T_STD_I32LE});
    const std::filesystem::path path = write_raw("f64.h5", sets);
    const Scene scene = load_hdf5(path);
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 0, 1}, 0.5f, {0.8f, 0.8f, 0.8f}, false);
    expect_cylinder(scene.cylinders[1], {1, 1, 1}, {1, 1, 2}, 0.25f, {0.8f, 0.8f, 0.8f}, true);
    EXPECT_TRUE(scene.indices.empty());
    expect_renderable(scene);
    std::filesystem::remove(path);
}

TEST(Hdf5, ValuesBreakingTheRulesNameTheFileDatasetAndRow) {
    const auto with = [](const std::string &name, std::vector<double> values) {
        std::vector<RawDataset> sets = two_rows();
        for (RawDataset &d : sets)
            if (d.name == name) d.values = std::move(values);
        return sets;
    };
    const struct {
        std::vector<RawDataset> sets;
        std::string message;
    } cases[] = {
        {with("radius", {0.5, -1}), "radius[1] must be > 0, got -1"},
        {with("radius", {0.5, 1e-50}), "radius[1] must be > 0, got 1e-50"},
        {with("base", {0, 0, 0, 1, 2e9, 1}), "base[1][1] must be between -1e9 and 1e9, got 2e+09"},
        {with("top", {0, 0, 1, 1, NAN, 1}), "top[1][1] must be a finite number, got nan"},
        {with("top", {0, 0, 0, 1, 1, 2}), "top[0] must differ from base[0], got [0, 0, 0]"},
        {with("base", {0, 0, 0, 1e300, 1, 1}), "base[1][0] must be within float range, got 1e+300"},
    };
    for (const auto &c : cases) {
        const std::filesystem::path path = write_raw("rules.h5", c.sets);
        EXPECT_EQ(hdf5_error(path), path.string() + ": " + c.message);
    }
    std::vector<RawDataset> sets = two_rows();
    sets.push_back({"color", {2, 3}, {0.5, 0.5, 0.5, 1, -0.5, 1}, H5T_IEEE_F32LE});
    const std::filesystem::path path = write_raw("rules.h5", sets);
    EXPECT_EQ(hdf5_error(path), path.string() + ": color[1][1] must be >= 0, got -0.5");
    std::filesystem::remove(path);
}

TEST(Hdf5, ShapesTypesAndMissingDatasetsAreRefused) {
    const auto replaced = [](RawDataset set) {
        std::vector<RawDataset> sets = two_rows();
        for (RawDataset &d : sets)
            if (d.name == set.name) d = std::move(set);
        if (set.name == "caps" || set.name == "color") sets.push_back(std::move(set));
        return sets;
    };
    const struct {
        std::vector<RawDataset> sets;
        std::string message;
    } cases[] = {
        {{{"base", {2, 3}, {0, 0, 0, 1, 1, 1}}, {"radius", {2}, {1, 1}}},
         "top is missing (a table holds base, top and radius, and optionally color and caps)"},
        {replaced({"base", {2, 4}, std::vector<double>(8, 0)}), "base must be N x 3, got 2 x 4"},
        {replaced({"base", {6}, std::vector<double>(6, 0)}), "base must be N x 3, got 6"},
        {replaced({"radius", {2, 1}, {1, 1}}), "radius must be N, got 2 x 1"},
        {replaced({"top", {3, 3}, std::vector<double>(9, 1)}),
         "top must have a row for each of the 2 rows of base, got 3"},
        {replaced({"radius", {2}, {1, 1}, H5T_STD_I32LE}), "radius must hold float32 or float64, got integers of 4 bytes"},
        {replaced({"caps", {2}, {1, 1}, H5T_IEEE_F32LE}), "caps must hold integers or booleans, got floats of 4 bytes"},
        {replaced({"color", {3, 3}, std::vector<double>(9, 1)}),
         "color must have a row for each of the 2 rows of base, got 3"},
    };
    for (const auto &c : cases) {
        const std::filesystem::path path = write_raw("shapes.h5", c.sets);
        EXPECT_EQ(hdf5_error(path), path.string() + ": " + c.message);
    }
    std::filesystem::remove(scratch("shapes.h5"));
}

TEST(Hdf5, ALinkInPlaceOfADatasetIsRefused) {
    std::vector<RawDataset> sets = two_rows();
    sets[0].name = "elsewhere";
    const std::filesystem::path path = write_raw("link.h5", sets);
    {
        const hdf5::File file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        ASSERT_GE(H5Lcreate_soft("/elsewhere", file.get(), "base", H5P_DEFAULT, H5P_DEFAULT), 0);
    }
    EXPECT_EQ(hdf5_error(path), path.string() + ": base must be a dataset of the file itself, not a link");
    std::filesystem::remove(path);
}

TEST(Hdf5, FilesThatAreNotHdf5AreRefusedBeforeHdf5OpensThem) {
    const std::filesystem::path text = scratch("text.h5");
    std::ofstream(text) << "x0,y0,z0\n";
    EXPECT_EQ(hdf5_error(text), text.string() + ": is not an HDF5 file (no HDF5 signature)");
    std::filesystem::remove(text);
    EXPECT_EQ(hdf5_error("/nonexistent-cylcast/t.h5"), "/nonexistent-cylcast/t.h5: cannot open: No such file or directory");
    EXPECT_EQ(hdf5_error("/dev/null"), "/dev/null: is not a regular file (an HDF5 table is read in place)");
    // The signature alone, then garbage: HDF5's own refusal.
    const std::filesystem::path broken = scratch("broken.h5");
    std::ofstream(broken, std::ios::binary) << std::string("\x89HDF\r\n\x1a\n", 8) << std::string(100, '\x7f');
    EXPECT_EQ(hdf5_error(broken), broken.string() + ": could not be opened as an HDF5 file");
    std::filesystem::remove(broken);
}

// What hdf5_fuzz found libhdf5 1.10.8 crashing on (a damaged root group): refused before
// HDF5 looks a name up in it.
TEST(Hdf5, DamagedRootGroupsThatCrashLibhdf5AreRefusedFirst) {
    for (const char *name : {"stab_lookup_segv.h5", "stab_lookup_segv_2.h5"}) {
        const std::filesystem::path path = std::filesystem::path(CYLCAST_SOURCE_DIR) / "tests/fuzz/hdf5_crashes" / name;
        EXPECT_EQ(hdf5_error(path), path.string() + ": is a damaged HDF5 file: its root group is not where its "
                                                    "superblock says (libhdf5 would crash on it)");
    }
}

// And datasets whose messages libhdf5 trusts: an enumeration (h5py's booleans, the
// caps) of another size than its base type, and a compact layout too small for its
// data, refused before the dataset is opened, while every table of the fuzzer's
// corpus, booleans included, still reads past those checks.
TEST(Hdf5, DatasetsThatLibhdf5MisreadsAreRefusedFirst) {
    const std::filesystem::path source = CYLCAST_SOURCE_DIR;
    const std::filesystem::path path = source / "tests/fuzz/hdf5_crashes/enum_size_overrun.h5";
    EXPECT_EQ(hdf5_error(path), path.string() + ": is a damaged HDF5 file: an enumeration's size is not its base "
                                                "type's (libhdf5 would overrun a buffer on it)");
    // A compact layout of fewer bytes than the dataset's shape and type need: libhdf5
    // reads from a null buffer.
    const std::filesystem::path compact = source / "tests/fuzz/hdf5_crashes/compact_too_small.h5";
    EXPECT_EQ(hdf5_error(compact), compact.string() + ": is a damaged HDF5 file: a compact dataset holds fewer bytes "
                                                      "than its shape and type need (libhdf5 would read past them)");
    int read = 0;
    for (const auto &entry : std::filesystem::directory_iterator(source / "tests/fuzz/hdf5_corpus")) {
        try {
            load_hdf5(entry.path());
            ++read;
        } catch (const InputError &error) {
            EXPECT_EQ(std::string(error.what()).find("an enumeration's size"), std::string::npos) << error.what();
        }
    }
    EXPECT_GE(read, 4);  // the good tables, booleans among them, are read
}

// A caps enumeration whose values its names do not map (hdf5_fuzz's): its flags are the
// stored values, the same whatever rows a share reads.
TEST(Hdf5, FlagsOfAnUnmappedEnumerationAreTheSameInEveryShare) {
    const std::filesystem::path path =
        std::filesystem::path(CYLCAST_SOURCE_DIR) / "tests/fuzz/hdf5_corpus/unmapped_enum_caps.h5";
    const Scene whole = load_hdf5(path, {});
    ASSERT_EQ(whole.cylinders.size(), 141u);
    std::size_t next = 0;
    for (unsigned index = 0; index < 3; ++index) {
        const Scene share = load_hdf5(path, {index, 3});
        for (std::size_t k = 0; k < share.cylinders.size(); ++k, ++next)
            EXPECT_EQ(share.cylinders[k].ends, whole.cylinders[next].ends) << "row " << next;
    }
    EXPECT_EQ(next, whole.cylinders.size());
}

Scene random_scene(std::size_t n, unsigned seed) {
    std::mt19937 random(seed);
    std::uniform_real_distribution<float> coordinate(-100, 100), unit(0, 1);
    Scene scene;
    for (std::size_t i = 0; i < n; ++i) {
        CylinderDesc c;
        c.base = {coordinate(random), coordinate(random), coordinate(random)};
        c.top = c.base + vec3(unit(random) + 0.5f, 0, 0);
        c.radius = unit(random) + 1e-3f;
        c.color = {unit(random), unit(random), unit(random)};
        c.ends = unit(random) < 0.5f ? kCapped : kOpen;
        scene.cylinders.push_back(c);
    }
    return scene;
}

bool same_bits(const CylinderDesc &a, const CylinderDesc &b) {
    return std::memcmp(&a.base, &b.base, sizeof a.base) == 0 && std::memcmp(&a.top, &b.top, sizeof a.top) == 0 &&
           std::memcmp(&a.radius, &b.radius, sizeof a.radius) == 0 &&
           std::memcmp(&a.color, &b.color, sizeof a.color) == 0 && a.ends == b.ends &&
           std::memcmp(&a.specular, &b.specular, sizeof a.specular) == 0;
}

// The shares of `count`, one after the other, are the whole file, each cylinder with
// its index (none for a single share, the whole), to the bit.
template <class Load>
void expect_shares_make_the_whole(const Scene &whole, unsigned count, Load &&load) {
    std::size_t next = 0;
    for (unsigned index = 0; index < count; ++index) {
        const Scene share = load(Share{index, count});
        ASSERT_EQ(share.indices.size(), count == 1 ? 0 : share.cylinders.size());
        for (std::size_t k = 0; k < share.cylinders.size(); ++k, ++next) {
            ASSERT_LT(next, whole.cylinders.size());
            if (count > 1) {
                EXPECT_EQ(share.indices[k], next);
            }
            EXPECT_TRUE(same_bits(share.cylinders[k], whole.cylinders[next])) << "share " << index << " of " << count;
        }
    }
    EXPECT_EQ(next, whole.cylinders.size()) << count << " shares";
}

TEST(Hdf5, TheConvertWriterReadsBackToTheBitAndSharesMakeTheWhole) {
    const Scene scene = random_scene(200001, 5);  // more than a block of rows
    const std::filesystem::path path = scratch("written.h5");
    write_scene_file(path, scene, scene.cylinders, nullptr);
    const Scene whole = load_hdf5(path);
    ASSERT_EQ(whole.cylinders.size(), scene.cylinders.size());
    for (std::size_t i = 0; i < whole.cylinders.size(); ++i) ASSERT_TRUE(same_bits(whole.cylinders[i], scene.cylinders[i])) << i;
    for (unsigned count : {1u, 2u, 3u, 4u, 7u})
        expect_shares_make_the_whole(whole, count, [&](Share share) { return load_hdf5(path, share); });
    std::filesystem::remove(path);
}

TEST(Hdf5, SharesOfASmallTableIncludeEmptyOnes) {
    const Scene scene = random_scene(5, 6);
    const std::filesystem::path path = scratch("small.h5");
    write_scene_file(path, scene, scene.cylinders, nullptr);
    const Scene whole = load_hdf5(path);
    for (unsigned count : {2u, 5u, 6u, 13u}) expect_shares_make_the_whole(whole, count, [&](Share s) { return load_hdf5(path, s); });
    const Scene empty = load_hdf5(path, {0, 13});
    EXPECT_TRUE(empty.cylinders.empty() && empty.indices.empty());
    std::filesystem::remove(path);
}

TEST(Hdf5, AnEmptySceneAndSpecularWeights) {
    Scene scene;
    const std::filesystem::path path = scratch("empty.h5");
    write_scene_file(path, scene, scene.cylinders, nullptr);
    EXPECT_TRUE(load_hdf5(path).cylinders.empty());
    scene = random_scene(3, 7);
    scene.cylinders[2].specular = 0.5f;
    EXPECT_THROW(write_scene_file(path, scene, scene.cylinders, nullptr), InputError);
    EXPECT_TRUE(load_hdf5(path).cylinders.empty());  // the old file stays
    EXPECT_NO_THROW(check_scene_output_path(scratch("t.hdf5")));
    EXPECT_THROW(check_scene_output_path(scratch("t.txt")), InputError);
    std::filesystem::remove(path);
}

// --- Shares of a scene file (scene_file.h: load_scene_share) ----------------------------

std::filesystem::path write_text(const std::string &name, const std::string &text) {
    return temporary(scratch(name).filename().c_str(), text);
}

std::string share_error(const std::filesystem::path &path, Share share) {
    try {
        load_scene_share(path, share);
    } catch (const InputError &error) {
        return error.what();
    }
    ADD_FAILURE() << "no InputError for " << path;
    return "";
}

TEST(SceneShare, SharesMakeTheWholeWithBracketsInStringsAndOddWhitespace) {
    // Strings hold brackets, braces, commas and escaped quotes, in the settings and beside
    // the array; whitespace of every kind sits between and inside records.
    const std::string text =
        "\xEF\xBB\xBF{ \"lights\" : [ {\"direction\":[1,-1,-1], \"space\": \"camera\"} ],\r\n"
        "  \"cylinders\"\t:\n[\n"
        "  {\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":1}\t,\n"
        "{ \"top\" : [ 1 , 2 , 3 ] , \"base\":[0,0,0], \"radius\" : 0.5, \"caps\": false } ,"
        "{\"base\":[0,0,0],\"top\":[1e0,0,0],\"radius\":2, \"color\": [0.1,0.2,0.3]}\r\n,\r\n"
        "\t{\"base\":[5,5,5],\"top\":[5,5,6],\"radius\":1e-3,\"specular\":0.25}\n],"
        "\n\"image\": {\"width\": 64, \"height\": 48} }\n";
    const std::filesystem::path path = write_text("odd.json", text);
    const Scene whole = load_scene(path, {.chunk_bytes = SIZE_MAX});
    ASSERT_EQ(whole.cylinders.size(), 4u);
    for (unsigned count : {1u, 2u, 3u, 4u, 5u, 9u, 1000u}) {
        for (std::size_t chunk : {std::size_t(1), std::size_t(40), std::size_t(1) << 20}) {
            expect_shares_make_the_whole(whole, count, [&](Share s) {
                Scene share = load_scene_share(path, s, {.chunk_bytes = chunk});
                EXPECT_EQ(share.image.width, 64);
                EXPECT_EQ(share.lights.size(), 1u);
                return share;
            });
        }
    }
    std::filesystem::remove(path);
}

TEST(SceneShare, StringsWithBracketsBracesAndEscapedQuotesDoNotCutRecords) {
    // Valid records may spell their keys with escapes; a record another share keeps may
    // hold any string, whose brackets, braces, commas and escaped quotes cut nothing.
    const std::string good = "{\"ba\\u0073e\":[0,0,0],\"top\":[0,0,1],\"radius\":1}";
    const std::string odd = "{\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":1,\"x]},{\\\"[\\\\\":\"}{][,\\\\\"}";
    std::string text = "{\"cylinders\": [" + good;
    for (int i = 1; i < 9; ++i) text += "," + (i == 6 ? odd : good);
    text += "]}";
    const std::filesystem::path path = write_text("strings.json", text);
    const std::string whole = error_of([&](std::string_view, const char *) { load_scene(path); }, "", "");
    EXPECT_NE(whole.find(": cylinders[6].\"x]},{\\\"[\\\\\" is not a known key"), std::string::npos) << whole;
    for (unsigned count : {2u, 3u, 9u}) {
        for (unsigned index = 0; index < count; ++index) {
            const Share share{index, count};
            if (share.first(9) <= 6 && 6 < share.end(9)) {
                EXPECT_EQ(share_error(path, share), whole);
                continue;
            }
            const Scene part = load_scene_share(path, share);
            ASSERT_EQ(part.cylinders.size(), share.end(9) - share.first(9));
            for (std::size_t k = 0; k < part.indices.size(); ++k) EXPECT_EQ(part.indices[k], share.first(9) + k);
        }
    }
    std::filesystem::remove(path);
}

TEST(SceneShare, TheSettingsKeysAroundTheArrayMayHoldItsName) {
    // "cylinders" as a string elsewhere and a key in a nested object are not the array.
    const std::string text = "{\"image\":{\"width\":8},\"lights\":[{\"direction\":[0,-1,0],\"space\":\"world\"}],"
                             "\"camera\":{\"eye\":[0,0,9],\"target\":[0,0,0]},\"cylinders\":[\"x\"]}";
    const std::filesystem::path path = write_text("names.json", text);
    EXPECT_EQ(share_error(path, {1, 2}), path.string() + ": cylinders[0] must be an object, got \"x\"");
    EXPECT_EQ(load_scene_share(path, {0, 2}).cylinders.size(), 0u);  // the share sees no record
    std::filesystem::remove(path);
}

TEST(SceneShare, ErrorsInAKeptRecordNameTheFileAndTheIndex) {
    std::string text = "{\"cylinders\": [\n";
    for (int i = 0; i < 10; ++i)
        text += std::string(i ? ",\n" : "") + "  {\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":" + (i == 7 ? "-1" : "1") + "}";
    text += "\n]}\n";
    const std::filesystem::path path = write_text("bad.json", text);
    const std::string whole = error_of([&](std::string_view, const char *) { load_scene(path); }, "", "");
    EXPECT_EQ(whole, path.string() + ": cylinders[7].radius must be > 0, got -1");
    EXPECT_EQ(share_error(path, {1, 2}), whole);
    EXPECT_EQ(share_error(path, {2, 3}), whole);
    EXPECT_EQ(load_scene_share(path, {0, 2}).cylinders.size(), 5u);  // the bad record is another share's
    // A syntax error in a kept record: the whole-file parse's words and position.
    std::string broken = text;
    broken.replace(broken.find("-1"), 2, "1 1");
    const std::filesystem::path syntax = write_text("syntax.json", broken);
    const std::string expected = error_of([&](std::string_view, const char *) { load_scene(syntax); }, "", "");
    EXPECT_EQ(share_error(syntax, {1, 2}), expected);
    std::filesystem::remove(path);
    std::filesystem::remove(syntax);
}

TEST(SceneShare, ANumberOnlyTheSecondOpinionReadsIsReadAsTheWholeFileReadsIt) {
    // simdjson gives up on an exponent of many digits; the whole-file load reads it
    // (json_diagnosis.h: read_number), and so does a share.
    const std::filesystem::path path = write_text("exponent.json",
                                                  "{\"cylinders\": [{\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":1},"
                                                  "{\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":1e0000000000000000000001}]}");
    const Scene whole = load_scene(path);
    ASSERT_EQ(whole.cylinders.size(), 2u);
    EXPECT_EQ(whole.cylinders[1].radius, 10);
    expect_shares_make_the_whole(whole, 2, [&](Share s) { return load_scene_share(path, s); });
    std::filesystem::remove(path);
}

TEST(SceneShare, BrokenStructureIsToldWhicheverShareIsRead) {
    const struct {
        const char *text;
        const char *message;
    } cases[] = {
        {"{\"cylinders\": [{\"base\":[0,0,0]}", "invalid JSON: the cylinders array opened at line 1, column 15 is not "
                                                "closed by the end of the file"},
        {"{\"cylinders\": [{}, ]}", "invalid JSON: trailing comma in the cylinders array before line 1, column 20"},
        {"{\"cylinders\": [,{}]}", "invalid JSON: no record before the comma at line 1, column 16"},
    };
    for (const auto &c : cases) {
        const std::filesystem::path path = write_text("structure.json", c.text);
        for (unsigned index : {0u, 1u}) EXPECT_EQ(share_error(path, {index, 2}), path.string() + ": " + c.message);
    }
    // The settings are parsed whole, with their messages and positions (the array's
    // contents become as many spaces).
    const std::filesystem::path path = write_text("settings.json",
                                                  "{\"cylinders\": [{\"base\":[0,0,0],\"top\":[0,0,1],\"radius\":1}],"
                                                  " \"ambient\": -1}");
    const std::string whole = error_of([&](std::string_view, const char *) { load_scene(path); }, "", "");
    EXPECT_EQ(share_error(path, {1, 2}), whole);
    std::filesystem::remove(path);
    std::filesystem::remove(scratch("structure.json"));
}

TEST(SceneShare, ALargeWrittenSceneAndItsTable) {
    Scene scene = random_scene(30000, 8);
    scene.lights.push_back({});
    const std::filesystem::path json = scratch("large.json"), table = scratch("large.h5");
    write_scene_file(json, scene, scene.cylinders, nullptr);
    write_scene_file(table, scene, scene.cylinders, nullptr);
    const Scene whole = load_scene(json);
    for (unsigned count : {2u, 3u, 8u}) {
        expect_shares_make_the_whole(whole, count, [&](Share s) { return load_scene_share(json, s); });
        expect_shares_make_the_whole(whole, count, [&](Share s) { return load_hdf5(table, s); });
        InputOptions options;
        options.share = {1, count};
        EXPECT_EQ(load_input(json, options).indices.front(), load_input(table, options).indices.front());
    }
    std::filesystem::remove(json);
    std::filesystem::remove(table);
}

TEST(SceneShare, OtherFormatsAreReadWholeAndCut) {
    const std::filesystem::path csv =
        write_text("cut.csv", "x0,y0,z0,x1,y1,z1,radius\n0,0,0,1,0,0,1\n0,0,0,2,0,0,1\n0,0,0,3,0,0,1\n");
    InputOptions options;
    options.share = {1, 2};
    const Scene share = load_input(csv, options);
    ASSERT_EQ(share.cylinders.size(), 2u);
    EXPECT_EQ(share.indices, (LargeVector<std::uint32_t>{1, 2}));
    EXPECT_EQ(share.cylinders[0].top.x, 2);
    options.share = {2, 2};
    EXPECT_THROW(load_input(csv, options), InputError);
    options.share = {0, 0};
    EXPECT_THROW(load_input(csv, options), InputError);
    std::filesystem::remove(csv);
}

}  // namespace
// A file that draws nothing says what it found and why (never a blank image without a word).
TEST(ImportWarnings, FilesThatDrawNothingSaySo) {
    std::vector<std::string> warnings;
    EXPECT_TRUE(parse_swc("# only a comment\n", "n.swc", &warnings).cylinders.empty());
    EXPECT_TRUE(parse_swc("1 3 0 0 0 0 -1\n2 3 0 0 0 0 1\n3 3 0 0 0 0 2\n", "z.swc", &warnings).cylinders.empty());
    EXPECT_TRUE(parse_csv("x0,y0,z0,x1,y1,z1,radius\n", "t.csv", &warnings).cylinders.empty());
    EXPECT_EQ(warnings, (std::vector<std::string>{
                            "n.swc: no samples to draw",
                            "z.swc: 3 samples and nothing to draw between them (every link has zero length, or "
                            "radius 0 at both ends)",
                            "t.csv: a header and no rows to draw"}));
    // A file that draws something says nothing.
    EXPECT_EQ(parse_swc("1 3 0 0 0 1 -1\n2 3 0 1 0 1 1\n", "a.swc", &warnings).cylinders.size(), 1u);
    EXPECT_EQ(parse_csv("x0,y0,z0,x1,y1,z1,radius\n0,0,0,0,1,0,1\n", "a.csv", &warnings).cylinders.size(), 1u);
    EXPECT_EQ(warnings.size(), 3u);
}

}  // namespace cylcast

namespace cylcast {
namespace {

// A colour of 0-255 in a table is read as a scene file reads it: accepted, and warned
// of where every cylinder has a component above 1 (scene/warnings.h).
TEST(Csv, ColoursOf255AreWarnedOfAsInJson) {
    const Scene table = parse_csv("x0,y0,z0,x1,y1,z1,radius,r,g,b\n0,0,0,0,1,0,1,255,128,0\n0,0,0,1,0,0,1,0,0,255\n",
                                  "pipes.csv");
    EXPECT_EQ(table.cylinders[0].color, glm::vec3(255, 128, 0));
    const Scene file = parse_scene(R"({"cylinders": [{"base": [0,0,0], "top": [0,1,0], "radius": 1, "color": [255,128,0]},
                                                    {"base": [0,0,0], "top": [1,0,0], "radius": 1, "color": [0,0,255]}]})",
                                   "pipes.csv");
    EXPECT_EQ(likely_mistakes(table, table.cylinders, "pipes.csv"), likely_mistakes(file, file.cylinders, "pipes.csv"));
    EXPECT_EQ(likely_mistakes(table, table.cylinders, "pipes.csv"),
              std::vector<std::string>{"pipes.csv: every cylinder's color has a component above 1: colours are linear, "
                                       "from 0 to 1 (0-255 values? divide them by 255)"});
}

}  // namespace
}  // namespace cylcast
