// The session (src/session/, include/cylcast/session.h) through the public API alone:
// renderers reused from render to render, turntables, progress and warnings, renders
// on several threads at once, and failed renders that leave nothing behind.
#include "cylcast/cylcast.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace api = cylcast::api;

namespace {

// A scene of `n` random cylinders from arrays, with `settings` as its scene file's keys.
struct RandomScene {
    std::vector<float> base, top, radius, color;

    RandomScene(int n, unsigned seed) {
        std::mt19937 random(seed);
        std::uniform_real_distribution<float> at(-3, 3), size(0.05f, 0.4f), unit(0, 1);
        for (int i = 0; i < n; ++i) {
            for (int c = 0; c < 3; ++c) {
                const float p = at(random);
                base.push_back(p);
                top.push_back(p + at(random) / 2 + (c == 1 ? 0.5f : 0));
                color.push_back(unit(random));
            }
            radius.push_back(size(random));
        }
    }

    api::Scene scene(const std::string &settings) const {
        return api::Scene::from_arrays({api::ArrayView(base, 3), api::ArrayView(top, 3), api::ArrayView(radius, 1),
                                        api::ArrayView(color, 3), {}},
                                       settings);
    }
};

// Four scenes that differ in size, cylinders and the kernel's features (plain,
// occlusion, a transparent background with highlights, fog with a point light).
std::vector<api::Scene> four_scenes() {
    const char *settings[] = {
        R"({"image": {"width": 64, "height": 48}})",
        R"({"image": {"width": 40, "height": 56, "spp": 2}, "ambient_occlusion": {"samples": 4}})",
        R"({"image": {"width": 50, "height": 30}, "background": "transparent", "material": {"specular": 0.5}})",
        R"({"image": {"width": 33, "height": 47}, "fog": true,
            "lights": [{"position": [0, 5, 5], "falloff": "inverse_square", "color": [30, 30, 30]}]})",
    };
    std::vector<api::Scene> scenes;
    for (unsigned i = 0; i < 4; ++i) scenes.push_back(RandomScene(60 + 40 * int(i), 100 + i).scene(settings[i]));
    return scenes;
}

bool same_bits(const api::Image &a, const api::Image &b) {
    return a.width == b.width && a.height == b.height && a.channels == b.channels && a.ids == b.ids &&
           a.values.size() == b.values.size() &&
           (a.values.empty() || std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)) == 0);
}

api::RenderOptions on(api::Backend backend) {
    api::RenderOptions options;
    options.backend = backend;
    options.threads = 1;
    return options;
}

// Resident memory, in bytes (/proc/self/statm's second field is in pages).
std::uint64_t resident_bytes() {
    std::ifstream statm("/proc/self/statm");
    std::uint64_t size = 0, resident = 0;
    statm >> size >> resident;
    return resident * std::uint64_t(sysconf(_SC_PAGESIZE));
}

}  // namespace

// One session renders scene after scene with the renderer it made first; each image
// is the one a session of its own gives.
TEST(Session, ReusesItsRendererAcrossScenes) {
    const std::vector<api::Scene> scenes = four_scenes();
    for (api::Backend backend : {api::Backend::vulkan, api::Backend::cpu}) {
        api::Session session(on(backend));
        std::string renderer;
        for (const api::Scene &scene : scenes) {
            for (api::Aov aov : api::all_aovs()) {
                api::Image reused;
                const api::RenderReport report = session.render(
                    scene, {.aov = aov}, [&](unsigned, api::Image &&image) { reused = std::move(image); });
                if (renderer.empty()) renderer = report.renderer;
                EXPECT_EQ(report.renderer, renderer);
                EXPECT_TRUE(same_bits(reused, api::render(scene, aov, on(backend)))) << api::name_of(aov);
            }
        }
        session.close();
    }
}

// A turntable hands over its frames in order, each the render of that frame's view.
TEST(Session, TurntableFramesAreTheirViews) {
    const api::Scene scene = four_scenes()[0];
    api::Session session(on(api::Backend::cpu));
    std::vector<api::Image> frames;
    std::vector<unsigned> order;
    const api::RenderReport report =
        session.render(scene, {.aov = api::Aov::color, .frames = 3, .orbit_degrees = 90},
                       [&](unsigned k, api::Image &&image) {
                           order.push_back(k);
                           frames.push_back(std::move(image));
                       });
    EXPECT_EQ(report.frames_written, 3u);
    ASSERT_EQ(order, (std::vector<unsigned>{0, 1, 2}));
    for (unsigned k = 0; k < 3; ++k) {
        const api::Image alone = session.render(scene, api::Aov::color, {.orbit = std::array<double, 2>{30.0 * k, 0}});
        EXPECT_TRUE(same_bits(frames[k], alone)) << k;
    }
    EXPECT_FALSE(same_bits(frames[0], frames[1]));
}

// Progress rises to its total; the warning callback hears what stderr would.
TEST(Session, ReportsProgressAndWarnings) {
    api::RenderOptions options = on(api::Backend::cpu);
    std::vector<api::Progress> seen;
    std::vector<std::string> warnings;
    options.progress = [&](const api::Progress &p) { seen.push_back(p); };
    options.warning = [&](const api::Warning &w) { warnings.push_back(w.text); };
    api::Session session(options);
    // Looking away from every cylinder: nothing is in view.
    const api::Scene away = RandomScene(5, 7).scene(
        R"({"camera": {"eye": [0, 0, 50], "target": [0, 0, 100]}, "image": {"width": 20, "height": 10}})");
    session.render(away, api::Aov::color);
    ASSERT_FALSE(seen.empty());
    EXPECT_EQ(seen.back().done, seen.back().total);
    EXPECT_EQ(seen.back().total, 200u);
    for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_GE(seen[i].done, seen[i - 1].done);
    EXPECT_EQ(warnings, std::vector<std::string>{"scene: no cylinder is in view"});
}

// Four sessions on four threads at once, on both backends, each rendering another
// scene; every image is bit for bit the one the same render gives alone. Also run
// under ThreadSanitizer (scripts/test-sanitized.sh).
TEST(Session, ConcurrentRendersMatchTheSameRendersAlone) {
    const std::vector<api::Scene> scenes = four_scenes();
    const api::Backend backends[] = {api::Backend::vulkan, api::Backend::cpu, api::Backend::vulkan, api::Backend::cpu};
    std::vector<api::Image> alone[4];
    for (int t = 0; t < 4; ++t)
        for (api::Aov aov : {api::Aov::color, api::Aov::id})
            alone[t].push_back(api::render(scenes[std::size_t(t)], aov, on(backends[t])));
    std::vector<api::Image> together[4];
    std::string errors[4];
    {
        std::vector<std::jthread> threads;
        for (int t = 0; t < 4; ++t) {
            threads.emplace_back([&, t] {
                try {
                    api::Session session(on(backends[t]));
                    for (int round = 0; round < 2; ++round)
                        for (api::Aov aov : {api::Aov::color, api::Aov::id})
                            together[t].push_back(session.render(scenes[std::size_t(t)], aov));
                    session.close();
                } catch (const std::exception &e) {
                    errors[t] = e.what();
                }
            });
        }
    }
    for (int t = 0; t < 4; ++t) {
        EXPECT_EQ(errors[t], "") << t;
        ASSERT_EQ(together[t].size(), 4u) << t;
        for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(same_bits(together[t][i], alone[t][i % 2])) << t << " " << i;
    }
}

// A render that fails (here its progress callback throws, once the renderer has
// rendered) frees its renderer, a Vulkan instance and device among them: 200 of them
// in one process leave resident memory where it was after the first few. Measured
// here: kept renderers grew it by 12 MB each (1.2 GB over 100), freed ones by nothing
// beyond the allocator's swings of +-40 MB. Without the validation layer, which
// itself keeps about 2 MB an instance it has seen, and not under the sanitizers,
// whose allocators hold freed memory back on purpose.
TEST(Session, FailedRendersLeaveNothingBehind) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    GTEST_SKIP() << "resident memory means nothing under a sanitizer's allocator; the plain build runs this";
#endif
    const char *validate = std::getenv("CYLCAST_VALIDATE");
    const std::string restore = validate != nullptr ? validate : "";
    unsetenv("CYLCAST_VALIDATE");
    const api::Scene scene = four_scenes()[0];
    api::RenderOptions options = on(api::Backend::vulkan);
    options.progress = [](const api::Progress &p) {
        if (p.done > 0) throw std::runtime_error("the front end gave up");
    };
    auto fail = [&] {
        api::Session session(options);
        EXPECT_THROW(session.render(scene, api::Aov::color), std::runtime_error);
    };
    for (int i = 0; i < 10; ++i) fail();  // the driver's caches and the allocator settle
    const std::uint64_t settled = resident_bytes();
    for (int i = 0; i < 190; ++i) fail();
    const std::uint64_t after = resident_bytes();
    if (validate != nullptr) setenv("CYLCAST_VALIDATE", restore.c_str(), 1);
    EXPECT_LT(after, settled + (std::uint64_t(96) << 20)) << settled << " -> " << after;
}
