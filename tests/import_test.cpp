// The SWC and CSV importers (src/import/): each rule of docs/importers.md and each
// error of docs/bad-input.md's SWC and CSV sections, cylinder by cylinder.
#include "import/csv.h"
#include "import/formats.h"
#include "import/import.h"
#include "import/swc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "render/frame_setup.h"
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

std::string swc_error(std::string_view text) { return error_of(parse_swc, text, "neuron.swc"); }
std::string csv_error(std::string_view text) { return error_of(parse_csv, text, "pipes.csv"); }

void expect_cylinder(const CylinderDesc &c, vec3 base, vec3 top, float radius, vec3 color, bool caps = true) {
    EXPECT_EQ(c.base, base);
    EXPECT_EQ(c.top, top);
    EXPECT_EQ(c.radius, radius);
    EXPECT_EQ(c.color, color);
    EXPECT_EQ(c.caps, caps);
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
    expect_cylinder(scene.cylinders[0], {1, 0, 0}, {2, 0, 0}, 0.5f, kBasal);   // sample 3, parent 2
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {1, 0, 0}, 0.75f, kAxon);   // sample 2, parent 1
    expect_cylinder(scene.cylinders[2], {2, 0, 0}, {2, 1.5f, -3}, 0.25f, kApical);
    expect_cylinder(scene.cylinders[3], {0, 0, 0}, {10, 2, 0.5f}, 0.1f, kOther);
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
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 0, 1}, 1, kAxon);
}

TEST(Swc, ASinglePointSomaIsACylinderAlongY) {
    const Scene scene = parse_swc("1 1 1 5 2 2 -1\n"
                                  "2 3 1 10 2 0.5 1\n"
                                  "3 2 1 0 2 0.25 1\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cylinder(scene.cylinders[0], {1, 3, 2}, {1, 7, 2}, 2, kSoma);
    expect_cylinder(scene.cylinders[1], {1, 5, 2}, {1, 10, 2}, 0.5f, kBasal);
    expect_cylinder(scene.cylinders[2], {1, 5, 2}, {1, 0, 2}, 0.25f, kAxon);
}

TEST(Swc, ALoneSomaPointOfZeroRadiusGivesNothing) {
    EXPECT_TRUE(parse_swc("1 1 0 0 0 0 -1\n", "neuron.swc").cylinders.empty());
    // Nor a soma too thin to differ from its centre as a float.
    EXPECT_TRUE(parse_swc("1 1 0 1e8 0 1e-3 -1\n", "neuron.swc").cylinders.empty());
}

TEST(Swc, AThreePointSomaIsItsChain) {
    // NeuroMorpho's form: the centre, then centre -+ r along y, both children of it.
    const Scene scene = parse_swc("1 1 0 0 0 3 -1\n"
                                  "2 1 0 -3 0 3 1\n"
                                  "3 1 0 3 0 3 1\n"
                                  "4 3 5 0 0 1 1\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, -3, 0}, 3, kSoma);
    expect_cylinder(scene.cylinders[1], {0, 0, 0}, {0, 3, 0}, 3, kSoma);
    expect_cylinder(scene.cylinders[2], {0, 0, 0}, {5, 0, 0}, 1, kBasal);
}

TEST(Swc, ASomaChainStaysAChain) {
    const Scene scene = parse_swc("10 1 0 0 0 4 -1\n"
                                  "11 1 0 2 0 5 10\n"
                                  "12 1 0 4 1 3 11\n"
                                  "13 4 0 9 1 1 12\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 3u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 2, 0}, 5, kSoma);
    expect_cylinder(scene.cylinders[1], {0, 2, 0}, {0, 4, 1}, 3, kSoma);
    expect_cylinder(scene.cylinders[2], {0, 4, 1}, {0, 9, 1}, 1, kApical);
}

TEST(Swc, ZeroLengthLinksAndZeroRadiiAreSkipped) {
    const Scene scene = parse_swc("1 2 0 0 0 1 -1\n"
                                  "2 2 0 0 0 1 1\n"       // at its parent's point: skipped
                                  "3 2 0 0 1 1 2\n"       // from that point on, as usual
                                  "4 3 0 0 1.0 0.5 3\n"   // zero length again, spelt otherwise
                                  "5 3 0 0 2 0 4\n"       // zero radius: skipped
                                  "6 3 0 0 3 0.5 5\n"     // still linked to 5's point
                                  "7 3 0 0 1e-50 1 1\n",  // as floats at its parent's point
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[0], {0, 0, 0}, {0, 0, 1}, 1, kAxon);
    expect_cylinder(scene.cylinders[1], {0, 0, 2}, {0, 0, 3}, 0.5f, kBasal);
}

TEST(Swc, AnyNegativeParentIsARootAndSeveralTreesAreFine) {
    const Scene scene = parse_swc("1 2 0 0 0 1 -1\n2 2 1 0 0 1 1\n"
                                  "7 3 5 0 0 1 -2\n8 3 6 0 0 1 7\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[1], {5, 0, 0}, {6, 0, 0}, 1, kBasal);
}

TEST(Swc, IndexZeroAndSparseIndicesAreFine) {
    const Scene scene = parse_swc("0 2 0 0 0 1 -1\n9000000000 2 1 0 0 1 0\n5 2 2 0 0 1 9000000000\n",
                                  "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 2u);
    expect_cylinder(scene.cylinders[1], {1, 0, 0}, {2, 0, 0}, 1, kAxon);
}

TEST(Swc, EmptyOrCommentOnlyFilesHaveNoCylinders) {
    EXPECT_TRUE(parse_swc("", "neuron.swc").cylinders.empty());
    EXPECT_TRUE(parse_swc("# only\n\n  # comments\r\n", "neuron.swc").cylinders.empty());
    EXPECT_TRUE(parse_swc("1 2 0 0 0 1 -1\n", "neuron.swc").cylinders.empty());  // a root alone, not a soma
}

TEST(Swc, ValuesAtTheLimitsAreAccepted) {
    const Scene scene = parse_swc("1 2 -1e9 1e9 0 1 -1\n2 2 1e9 -1e9 1000000010 1e9 1\n", "neuron.swc");
    ASSERT_EQ(scene.cylinders.size(), 1u);
    expect_cylinder(scene.cylinders[0], {-1e9f, 1e9f, 0}, {1e9f, -1e9f, 1e9f}, 1e9f, kAxon);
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
        {"1 1 0 999999000 0 2000 -1\n",
         "neuron.swc: line 1: radius takes the soma (y + radius) beyond -1e9..1e9, got 2000"},
        {"1 1 0 -999999000 0 2000 -1\n",
         "neuron.swc: line 1: radius takes the soma (y - radius) beyond -1e9..1e9, got 2000"},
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

TEST(Csv, HeaderErrorsNameTheColumns) {
    const std::pair<std::string, std::string> cases[] = {
        {"", "pipes.csv: line 1: the header row is missing (the file is empty)"},
        {"\r\n \n", "pipes.csv: line 1: the header row is missing (the file is empty)"},
        {"x0,y0,z0,x1,y1,z1,radius,colour, id\n",
         "pipes.csv: header (line 1): unknown columns colour, id (known: x0, y0, z0, x1, y1, z1, radius, r, g, b, "
         "caps; a column with an empty name is ignored)"},
        {"x0,y0,z0,x1,y1,z1,radius,\"my col\"\n",
         "pipes.csv: header (line 1): unknown column \"my col\" (known: x0, y0, z0, x1, y1, z1, radius, r, g, b, "
         "caps; a column with an empty name is ignored)"},
        {"x0,y0,z0,x1,y1,z1,radius,X0\n", "pipes.csv: header (line 1): column x0 appears twice (fields 1 and 8)"},
        {"\nx0,y0,x1,y1,z1\n", "pipes.csv: header (line 2): required column missing: z0, radius"},
        {"x0,y0,z0,x1,y1,z1,radius,r,b\n",
         "pipes.csv: header (line 1): columns r, g and b come together or not at all: g missing"},
        {"x0,y0,z0,x1,y1,z1,radius,r\n",
         "pipes.csv: header (line 1): columns r, g and b come together or not at all: g, b missing"},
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
        {"0,0,0,0,1,0,1,0,0,0,1 0\n", "pipes.csv: row 1 (line 2), column caps: must be 0 or 1 (or false or true), got \"1 0\""},
        {"0,0,0,0,1,0,1,0,0,0,yes\n", "pipes.csv: row 1 (line 2), column caps: must be 0 or 1 (or false or true), got yes"},
        {"0,0,0,0,1,0,1,0,1.5,0,1\n", "pipes.csv: row 1 (line 2), column g: must be between 0 and 1, got 1.5"},
        {"0,0,0,0,1,0,1,0,0,-0.1,1\n", "pipes.csv: row 1 (line 2), column b: must be between 0 and 1, got -0.1"},
        {"0,0,0,0,1,0,1,nan,0,0,1\n", "pipes.csv: row 1 (line 2), column r: must be a finite number, got nan"},
        {"0,0,inf,0,1,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), column z0: must be a finite number, got inf"},
        {"0,0,0,0,1,0,1,0,0,0,1\n\"1,5\",0,0,0,1,0,1,0,0,0,1\n",
         "pipes.csv: row 2 (line 3), column x0: must be a number, got \"1,5\""},
        {"0,0,0,-2e9,1,0,1,0,0,0,1\n", "pipes.csv: row 1 (line 2), column x1: must be between -1e9 and 1e9, got -2e9"},
        {"1,2,3,1,2,3,1,0,0,0,1\n",
         "pipes.csv: row 1 (line 2), columns x1, y1, z1: must differ from x0, y0, z0 (as floats), got 1, 2, 3"},
        {"0,1e-50,0,0,0,0,1,0,0,0,1\n",
         "pipes.csv: row 1 (line 2), columns x1, y1, z1: must differ from x0, y0, z0 (as floats), got 0, 0, 0"},
    };
    for (const auto &[text, message] : cases) EXPECT_EQ(csv_error(header + text), message) << text;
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
    EXPECT_EQ(scene.cylinders[999999].caps, true);
    EXPECT_EQ(scene.cylinders[999998].caps, false);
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
    EXPECT_TRUE(std::any_of(pipes.cylinders.begin(), pipes.cylinders.end(), [](const CylinderDesc &c) { return !c.caps; }));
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
                       "molecules also .gz, .swc, .csv)");
    const std::string known = message.substr(message.find("(known: "));
    for (const Extension &e : kExtensions) {
        if (e.spelling.empty()) continue;
        const bool listed = known.find(" " + std::string(e.spelling) + ",") != std::string::npos ||
                            known.find(" " + std::string(e.spelling) + ")") != std::string::npos;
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
            return r.find("`" + std::string(e.spelling) + "`") != std::string::npos;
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

}  // namespace
}  // namespace cylcast
