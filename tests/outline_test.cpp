// Outlines (src/image/outline.h): which pixels they touch, how much, and that bands
// do not change them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "cpu/cpu_renderer.h"
#include "image/outline.h"
#include "render/frame_setup.h"
#include "scene/scene_file.h"
#include "test_scenes.h"

namespace {

using namespace cylcast;
using kernel::PixelOut;

const glm::vec3 kGrey(0.5f, 0.6f, 0.7f);
const glm::vec3 kInk(0.1f, 0.2f, 0.3f);

PixelOut pixel(std::uint32_t id, float depth) {
    PixelOut p{};
    p.color = id == 0 ? glm::vec3(0.25f) : kGrey;
    p.depth = id == 0 ? HUGE_VALF : depth;
    p.normal = {0, 0, 1};
    p.id = id;
    return p;
}

// A frame whose pixel (x, y) is made by `at`.
template <typename At>
Frame frame(unsigned width, unsigned height, At at) {
    Frame f{width, height, 0, {}};
    for (unsigned y = 0; y < height; ++y)
        for (unsigned x = 0; x < width; ++x) f.pixels.push_back(at(x, y));
    return f;
}

bool same_bytes(const PixelOut &a, const PixelOut &b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_bytes(const Frame &a, const Frame &b) {
    if (a.width != b.width || a.height != b.height || a.first_row != b.first_row) return false;
    for (std::size_t i = 0; i < a.pixels.size(); ++i)
        if (!same_bytes(a.pixels[i], b.pixels[i])) return false;
    return a.pixels.size() == b.pixels.size();
}

// Everything but the colour of each pixel is as rendered.
void expect_aovs_kept(const Frame &before, const Frame &after) {
    ASSERT_EQ(before.pixels.size(), after.pixels.size());
    for (std::size_t i = 0; i < before.pixels.size(); ++i) {
        PixelOut a = before.pixels[i], b = after.pixels[i];
        a.color = b.color = {};
        EXPECT_TRUE(same_bytes(a, b)) << "pixel " << i;
    }
}

// Left of column `split` cylinder 1 at depth 10, right of it `right`.
Frame split_frame(unsigned split, PixelOut right) {
    return frame(12, 5, [&](unsigned x, unsigned) { return x < split ? pixel(1, 10) : right; });
}

glm::vec3 color_at(const Frame &f, unsigned x, unsigned y) {
    return f.pixels[std::size_t(y) * f.width + x].color;
}

TEST(Outline, UniformFrameIsUnchanged) {
    Frame f = frame(9, 7, [](unsigned, unsigned) { return pixel(3, 4); });
    EXPECT_TRUE(same_bytes(outline_frame(f, {.width = 3, .color = kInk}), f));
}

TEST(Outline, BackgroundOnlyIsUnchanged) {
    Frame f = frame(9, 7, [](unsigned, unsigned) { return pixel(0, 0); });
    EXPECT_TRUE(same_bytes(outline_frame(f, {.width = 5, .color = kInk}), f));
}

// The nearer side of an id edge takes the line; a width of 1 covers just its column.
TEST(Outline, WidthOneIsTheColumnOnTheNearSide) {
    const Frame f = split_frame(6, pixel(2, 20));
    const Frame out = outline_frame(f, {.width = 1, .color = kInk});
    for (unsigned y = 0; y < f.height; ++y) {
        for (unsigned x = 0; x < f.width; ++x) EXPECT_EQ(color_at(out, x, y), x == 5 ? kInk : kGrey) << x << "," << y;
    }
    expect_aovs_kept(f, out);
    // Nearer on the right, the line moves across.
    const Frame behind = frame(12, 5, [](unsigned x, unsigned) { return x < 6 ? pixel(1, 30) : pixel(2, 20); });
    EXPECT_EQ(color_at(outline_frame(behind, {.width = 1, .color = kInk}), 6, 2), kInk);
    EXPECT_EQ(color_at(outline_frame(behind, {.width = 1, .color = kInk}), 5, 2), kGrey);
}

TEST(Outline, SilhouettesAreDrawnOnTheCylinder) {
    const Frame f = split_frame(6, pixel(0, 0));
    const Frame out = outline_frame(f, {.width = 1, .color = kInk});
    EXPECT_EQ(color_at(out, 5, 0), kInk);
    EXPECT_EQ(color_at(out, 6, 0), glm::vec3(0.25f));  // background never seeds
}

// A width of 3 covers the seeds and a pixel either side; 2 half-covers those.
TEST(Outline, WiderLinesSpreadEvenly) {
    const Frame f = split_frame(6, pixel(2, 20));
    const Frame three = outline_frame(f, {.width = 3, .color = kInk});
    const Frame two = outline_frame(f, {.width = 2, .color = kInk});
    for (unsigned x = 0; x < f.width; ++x) {
        const bool covered = x >= 4 && x <= 6;
        EXPECT_EQ(color_at(three, x, 2), covered ? kInk : kGrey) << x;
    }
    const glm::vec3 half(0.3f, 0.4f, 0.5f);  // halfway from kGrey to kInk
    EXPECT_EQ(color_at(two, 5, 2), kInk);
    for (unsigned x : {4u, 6u}) {
        for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(color_at(two, x, 2)[c], half[c]) << x;
    }
    EXPECT_EQ(color_at(two, 3, 2), kGrey);
    EXPECT_EQ(color_at(two, 7, 2), kGrey);
}

TEST(Outline, FractionalWidthFadesTheSeeds) {
    const Frame out = outline_frame(split_frame(6, pixel(2, 20)), {.width = 0.5, .color = kInk});
    const glm::vec3 expected = kGrey * 0.25f + kInk * 0.75f;
    for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(color_at(out, 5, 1)[c], expected[c]);
    EXPECT_EQ(color_at(out, 4, 1), kGrey);
    EXPECT_EQ(color_at(out, 6, 1), kGrey);
}

// One cylinder's depth jumping by more than 5 % of the nearer depth is an edge; a
// smaller step is a smooth surface.
TEST(Outline, DepthJumpsAreRelativeToTheDepth) {
    EXPECT_FALSE(is_edge(pixel(1, 10), pixel(1, 10.4f)));
    EXPECT_TRUE(is_edge(pixel(1, 10), pixel(1, 11)));
    EXPECT_FALSE(is_edge(pixel(1, 100), pixel(1, 104)));
    EXPECT_TRUE(is_edge(pixel(1, 100), pixel(1, 106)));
    EXPECT_TRUE(is_edge(pixel(1, 10), pixel(0, 0)));
    EXPECT_TRUE(is_edge(pixel(1, 10), pixel(2, 10)));
    EXPECT_FALSE(is_edge(pixel(0, 0), pixel(0, 0)));
    const Frame smooth = split_frame(6, pixel(1, 10.4f)), jump = split_frame(6, pixel(1, 11));
    EXPECT_TRUE(same_bytes(outline_frame(smooth, {.width = 2, .color = kInk}), smooth));
    EXPECT_EQ(color_at(outline_frame(jump, {.width = 1, .color = kInk}), 5, 3), kInk);
}

// Pixels beside an edge, on either side.
std::vector<bool> beside_edges(const Frame &f) {
    std::vector<bool> beside(f.pixels.size(), false);
    for (unsigned y = 0; y < f.height; ++y) {
        for (unsigned x = 0; x < f.width; ++x) {
            const std::size_t i = std::size_t(y) * f.width + x;
            for (std::size_t j : {i + 1, i + f.width}) {
                if ((j == i + 1 && x + 1 == f.width) || (j == i + f.width && y + 1 == f.height)) continue;
                if (is_edge(f.pixels[i], f.pixels[j])) beside[i] = beside[j] = true;
            }
        }
    }
    return beside;
}

// Whether a pixel beside an edge lies nearer (x, y) than `limit` pixels.
bool near_an_edge(const Frame &f, const std::vector<bool> &beside, unsigned x, unsigned y, double limit) {
    for (unsigned v = 0; v < f.height; ++v) {
        for (unsigned u = 0; u < f.width; ++u) {
            const double dx = double(u) - x, dy = double(v) - y;
            if (beside[std::size_t(v) * f.width + u] && std::sqrt(dx * dx + dy * dy) < limit) return true;
        }
    }
    return false;
}

// Cylinders crossing in front of each other and of the background, with a light.
Frame rendered(int width, int height) {
    Scene s = test::empty_scene(width, height);
    s.lights.push_back({{-1, -1, -1}, {1, 1, 1}});
    s.cylinders.push_back(test::cylinder({-1.5f, -5, 0}, {-1.5f, 5, 0}, 1));
    s.cylinders.push_back(test::cylinder({-5, 0, 2}, {5, 0.5f, 2}, 0.7f));
    s.cylinders.push_back(test::cylinder({-5, 2.5f, -3}, {5, 2.5f, -3}, 0.7f));
    s.cylinders.push_back(test::cylinder({1, -4, -1}, {3, 4, 1}, 0.5f, false));
    return CpuRenderer(2).render(prepare_scene(s));
}

TEST(Outline, RenderedSceneChangesOnlyPixelsNearEdges) {
    const Frame f = rendered(48, 40);
    const std::vector<bool> beside = beside_edges(f);
    for (double width : {0.5, 1.0, 2.5, 4.0}) {
        const Frame out = outline_frame(f, {.width = width, .color = kInk});
        expect_aovs_kept(f, out);
        std::size_t changed = 0;
        for (unsigned y = 0; y < f.height; ++y) {
            for (unsigned x = 0; x < f.width; ++x) {
                if (color_at(out, x, y) == color_at(f, x, y)) continue;
                ++changed;
                EXPECT_TRUE(near_an_edge(f, beside, x, y, width / 2 + 0.5)) << width << ": " << x << "," << y;
            }
        }
        EXPECT_GT(changed, 150u) << width;
    }
}

// Bands of any height, the last one short, give the bytes of the whole image.
TEST(Outline, BandsGiveTheWholeImagesBytes) {
    const Frame f = rendered(40, 37);
    for (double width : {1.0, 2.5, 7.0}) {
        const Frame whole = outline_frame(f, {.width = width, .color = kInk});
        for (unsigned rows : {1u, 2u, 5u, 16u, 37u}) {
            BandOutliner outliner({.width = width, .color = kInk}, f.height);
            Frame joined{f.width, 0, 0, {}};
            for (unsigned first = 0; first < f.height; first += rows) {
                const unsigned count = std::min(rows, f.height - first);
                Frame band{f.width, count, first, {}};
                band.pixels.assign(f.pixels.begin() + std::ptrdiff_t(first * f.width),
                                   f.pixels.begin() + std::ptrdiff_t((first + count) * f.width));
                const Frame out = outliner.add(band);
                EXPECT_EQ(out.first_row, joined.height) << width << ", rows " << rows;
                joined.pixels.insert(joined.pixels.end(), out.pixels.begin(), out.pixels.end());
                joined.height += out.height;
            }
            EXPECT_TRUE(same_bytes(joined, whole)) << width << ", rows " << rows;
        }
    }
}

// Ids 1 and 2 pieces of one surface, 3 a surface of its own: objects[id].
const std::vector<std::uint32_t> kObjects{0, 1, 1, 3};

TEST(Outline, PiecesOfOneObjectMeetWithoutAnEdgeButNotAtADepthJump) {
    EXPECT_FALSE(is_edge(pixel(1, 10), pixel(2, 10.2f), kObjects));
    EXPECT_TRUE(is_edge(pixel(1, 10), pixel(2, 10.2f)));  // without the table, each id is its own
    EXPECT_TRUE(is_edge(pixel(1, 10), pixel(2, 12), kObjects));
    EXPECT_TRUE(is_edge(pixel(2, 10), pixel(3, 10), kObjects));
    EXPECT_TRUE(is_edge(pixel(2, 10), pixel(0, 0), kObjects));
    EXPECT_FALSE(is_edge(pixel(0, 0), pixel(0, 0), kObjects));
    const Frame f = split_frame(6, pixel(2, 10));
    EXPECT_TRUE(same_bytes(outline_frame(f, {.width = 2, .color = kInk, .objects = kObjects}), f));
    EXPECT_FALSE(same_bytes(outline_frame(f, {.width = 2, .color = kInk}), f));
}

// A scene file's tubes rendered from +z, and each id's object as the object AOV
// numbers them (session/objects.h): the id of the object's first piece.
struct Rendered {
    Frame frame;
    std::vector<std::uint32_t> objects;
};

Rendered render_tubes(const std::string &tubes) {
    const Scene scene = parse_scene(R"({"camera": {"eye": [0, 0, 14], "target": [0, 0, 0]}, "image": {"width": 160, "height": 120},
                                        "lights": [{"direction": [-1, -1, -1]}], "cylinders": [], "tubes": )" + tubes + "}",
                                    "tubes.json");
    Rendered r{CpuRenderer(2).render(prepare_scene(scene)), {0}};
    for (std::uint32_t i = 0; i < scene.cylinders.size(); ++i) {
        std::uint32_t first = i;
        while (first > 0 && scene.cylinders[first - 1].object == scene.cylinders[i].object) --first;
        r.objects.push_back(first + 1);
    }
    return r;
}

// Pixels the outline changed with no background within two pixels: lines inside the
// picture, not at its silhouettes.
std::size_t inner_lines(const Frame &before, const Frame &after) {
    std::size_t count = 0;
    for (unsigned y = 2; y + 2 < before.height; ++y) {
        for (unsigned x = 2; x + 2 < before.width; ++x) {
            if (color_at(before, x, y) == color_at(after, x, y)) continue;
            bool inside = true;
            for (unsigned v = y - 2; v <= y + 2; ++v)
                for (unsigned u = x - 2; u <= x + 2; ++u) inside = inside && before.pixels[v * before.width + u].id != 0;
            count += inside;
        }
    }
    return count;
}

std::string points(int count, const auto &at) {
    std::string text;
    for (int k = 0; k < count; ++k) {
        const glm::vec3 p = at(k);
        text += (k ? ", [" : "[") + std::to_string(p.x) + ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + "]";
    }
    return "[" + text + "]";
}

TEST(Outline, ATubesJointsDrawNoLine) {
    const std::string straight = points(7, [](int k) { return glm::vec3(-4.5f + 1.5f * float(k), 0, 0); });
    const Rendered r = render_tubes(R"([{"points": )" + straight + R"(, "radius": 0.8}])");
    const OutlineStyle style{.width = 1, .color = kInk, .objects = r.objects};
    EXPECT_EQ(inner_lines(r.frame, outline_frame(r.frame, style)), 0u);
    EXPECT_GT(inner_lines(r.frame, outline_frame(r.frame, {.width = 1, .color = kInk})), 0u);  // a line a joint by id
}

TEST(Outline, TwoTubesCrossingDrawALine) {
    const std::string across = points(5, [](int k) { return glm::vec3(-4 + 2 * float(k), 0, 0); });
    const std::string up = points(5, [](int k) { return glm::vec3(0, -4 + 2 * float(k), 0.3f); });
    const Rendered r = render_tubes(R"([{"points": )" + across + R"(, "radius": 0.8}, {"points": )" + up +
                                    R"(, "radius": 0.8}])");
    const Frame out = outline_frame(r.frame, {.width = 1, .color = kInk, .objects = r.objects});
    EXPECT_GT(inner_lines(r.frame, out), 10u);
}

TEST(Outline, AHelixCrossingItselfDrawsALine) {
    const std::string helix = points(61, [](int k) {
        const float t = float(k) * 4 * 3.14159265f / 60;
        return glm::vec3(3 * std::cos(t), -4 + 8 * float(k) / 60, 3 * std::sin(t));
    });
    const Rendered r = render_tubes(R"([{"points": )" + helix + R"(, "radius": 0.5}])");
    const Frame out = outline_frame(r.frame, {.width = 1, .color = kInk, .objects = r.objects});
    EXPECT_GT(inner_lines(r.frame, out), 10u);
    for (std::uint32_t id = 1; id < r.objects.size(); ++id) EXPECT_EQ(r.objects[id], 1u);
}

}  // namespace
