// The rules of src/scene/cylinder_rules.h at their bounds, and the scene file and the
// CSV importer, which word their messages each its own way, holding a value to the
// same rule. (The API's arrays are held to them in tests/api_test.cpp and python/tests.)
#include "scene/cylinder_rules.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "import/csv.h"
#include "scene/scene_file.h"
#include "util/error.h"

namespace cylcast {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string problem(const char *text) {
    return text == nullptr ? "(none)" : text;
}

TEST(CylinderRules, NumbersAreFiniteAndWithinFloatRange) {
    EXPECT_EQ(problem(rules::finite(DBL_MAX)), "(none)");
    EXPECT_EQ(problem(rules::finite(kInf)), "must be a finite number");
    EXPECT_EQ(problem(rules::finite(kNan)), "must be a finite number");
    EXPECT_EQ(problem(rules::float_range(-FLT_MAX)), "(none)");
    EXPECT_EQ(problem(rules::float_range(3.5e38)), "must be within float range");
    EXPECT_EQ(problem(rules::float_range(kInf)), "must be within float range");
    EXPECT_EQ(problem(rules::float_range(kNan)), "must be within float range");
}

// A float's neighbours at 1e9 are 64 apart: 1000000010 rounds to 1e9, 1000000100 past it.
TEST(CylinderRules, CoordinatesAndRadiiAreBoundedOnceRounded) {
    for (double x : {0.0, 1e9, -1e9, 1000000010.0, -1000000010.0}) {
        EXPECT_EQ(problem(rules::coordinate(x)), "(none)") << x;
        EXPECT_EQ(problem(rules::radius_range(x)), "(none)") << x;
    }
    for (double x : {1000000100.0, -1000000100.0, 2e9, 1e300, kInf, -kInf, kNan}) {
        EXPECT_EQ(problem(rules::coordinate(x)), "must be between -1e9 and 1e9") << x;
        EXPECT_EQ(problem(rules::radius_range(x)), "must be <= 1e9") << x;
    }
}

TEST(CylinderRules, APositiveNumberIsOneAfterRounding) {
    EXPECT_EQ(problem(rules::positive(std::numeric_limits<float>::denorm_min())), "(none)");
    EXPECT_EQ(problem(rules::positive(static_cast<float>(1e-50))), "must be > 0");
    EXPECT_EQ(problem(rules::positive(-0.0f)), "must be > 0");
    EXPECT_EQ(problem(rules::positive(-1)), "must be > 0");
    EXPECT_EQ(problem(rules::non_negative(-0.0)), "(none)");
    EXPECT_EQ(problem(rules::non_negative(-1e-300)), "must be >= 0");
}

TEST(CylinderRules, ColourComponentsAreBounded) {
    EXPECT_EQ(problem(rules::color_component(0)), "(none)");
    EXPECT_EQ(problem(rules::color_component(1e6)), "(none)");
    EXPECT_EQ(problem(rules::color_component(1000000.1)), "must be <= 1e6");
    EXPECT_EQ(problem(rules::color_component(-1e-9)), "must be >= 0");
    EXPECT_EQ(problem(rules::unit(1)), "(none)");
    EXPECT_EQ(problem(rules::unit(1.0000001)), "must be between 0 and 1");
    EXPECT_EQ(problem(rules::unit(-1e-9)), "must be between 0 and 1");
}

TEST(CylinderRules, TheEndsMustDiffer) {
    EXPECT_EQ(problem(rules::distinct_ends({1, 2, 3}, {1, 2, 3})), "must differ from base");
    EXPECT_EQ(problem(rules::distinct_ends({1, 2, 3}, {1, 2, 3.0000005f})), "(none)");
}

// What the scene file and the CSV importer say of a cylinder whose base's x is `x` and
// whose radius is `radius`: nothing when they accept it.
std::string json_problem(const std::string &x, const std::string &radius) {
    try {
        parse_scene(R"({"cylinders": [{"base": [)" + x + R"(, 0, 0], "top": [0, 0, 1], "radius": )" + radius + "}]}",
                    "scene.json");
    } catch (const InputError &error) {
        return error.what();
    }
    return "";
}

std::string csv_problem(const std::string &x, const std::string &radius) {
    try {
        parse_csv("x0,y0,z0,x1,y1,z1,radius\n" + x + ",0,0,0,0,1," + radius + "\n", "pipes.csv");
    } catch (const InputError &error) {
        return error.what();
    }
    return "";
}

TEST(CylinderRules, TheSceneFileAndTheCsvImporterHoldValuesToTheSameRules) {
    for (const char *x : {"1e9", "-1000000010", "1000000100", "-2e9", "1e39"}) {
        const bool accepted = rules::coordinate(std::strtod(x, nullptr)) == nullptr;
        EXPECT_EQ(json_problem(x, "1").empty(), accepted) << x;
        EXPECT_EQ(csv_problem(x, "1").empty(), accepted) << x;
    }
    EXPECT_EQ(json_problem("1000000100", "1"), "scene.json: cylinders[0].base[0] must be between -1e9 and 1e9, got 1000000100");
    EXPECT_EQ(csv_problem("1000000100", "1"),
              "pipes.csv: row 1 (line 2), column x0: must be between -1e9 and 1e9, got 1000000100");
    for (const char *radius : {"1e-50", "0", "-1", "1.5e-45", "1e9", "1000000010", "1000000100"}) {
        const double r = std::strtod(radius, nullptr);
        const bool accepted = rules::coordinate(r) == nullptr && rules::positive(static_cast<float>(r)) == nullptr;
        EXPECT_EQ(json_problem("0", radius).empty(), accepted) << radius;
        EXPECT_EQ(csv_problem("0", radius).empty(), accepted) << radius;
    }
    EXPECT_EQ(json_problem("0", "1e-50"), "scene.json: cylinders[0].radius must be > 0, got 1e-50");
    EXPECT_EQ(csv_problem("0", "-1"), "pipes.csv: row 1 (line 2), column radius: must be > 0, got -1");
}

}  // namespace
}  // namespace cylcast
