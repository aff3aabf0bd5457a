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
#include <filesystem>
#include <fstream>
#include <optional>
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

// A turntable hands over its frames in order, each the one a frame range renders alone
// (a framed scene's frames share one fit: scene/framing.h, turntable_camera).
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
        api::Image alone;
        session.render(scene,
                       {.aov = api::Aov::color, .frames = 3, .orbit_degrees = 90,
                        .frame_range = std::array<unsigned, 2>{k, k}},
                       [&](unsigned, api::Image &&image) { alone = std::move(image); });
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

namespace {

std::string file_bytes(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A folder of its own for one test's files.
std::string scratch_folder(const std::string &name) {
    std::string folder = ::testing::TempDir() + "cylcast_session_" + name + "_" + std::to_string(getpid());
    std::filesystem::remove_all(folder);
    std::filesystem::create_directories(folder);
    return folder;
}

}  // namespace

// A job array's share of a turntable (--frame-range) and frames a dealer hands out
// (the frames split) are each the bytes of the same frame of the whole turntable,
// under the same names, and nothing else is written.
TEST(Session, FrameRangesAndDealtFramesAreTheWholeTurntables) {
    const api::Scene scene = four_scenes()[3];  // fog and a point light
    const std::string folder = scratch_folder("frames");
    api::Session session(on(api::Backend::cpu));
    const api::RenderRequest whole{.frames = 5, .orbit_degrees = 200};
    session.render_to_files(scene, whole, folder + "/whole_%02d.png");

    api::RenderRequest range = whole;
    range.frame_range = std::array<unsigned, 2>{1, 3};
    EXPECT_EQ(session.render_to_files(scene, range, folder + "/range_%02d.png").frames_written, 3u);
    api::RenderRequest dealt = whole;
    std::vector<unsigned> deck{4, 0};
    dealt.next_frame = [&]() -> std::optional<unsigned> {
        if (deck.empty()) return std::nullopt;
        const unsigned k = deck.front();
        deck.erase(deck.begin());
        return k;
    };
    EXPECT_EQ(session.render_to_files(scene, dealt, folder + "/dealt_%02d.png").frames_written, 2u);
    for (unsigned k = 0; k < 5; ++k) {
        const std::string name = "_0" + std::to_string(k) + ".png";
        const std::string frame = file_bytes(folder + "/whole" + name);
        ASSERT_FALSE(frame.empty()) << k;
        const bool ranged = k >= 1 && k <= 3, was_dealt = k == 0 || k == 4;
        EXPECT_EQ(file_bytes(folder + "/range" + name), ranged ? frame : "") << k;
        EXPECT_EQ(file_bytes(folder + "/dealt" + name), was_dealt ? frame : "") << k;
    }
    std::filesystem::remove_all(folder);
}

// A frame range is checked before anything renders, naming the flag and its values.
TEST(Session, FrameRangesOutsideTheTurntableAreRefused) {
    const api::Scene scene = four_scenes()[0];
    api::Session session(on(api::Backend::cpu));
    auto refusal = [&](unsigned frames, unsigned first, unsigned last) {
        api::RenderRequest request{.frames = frames};
        request.frame_range = std::array<unsigned, 2>{first, last};
        try {
            session.render(scene, request, [](unsigned, api::Image &&) {});
        } catch (const api::InputError &e) {
            return std::string(e.what());
        }
        return std::string("rendered");
    };
    EXPECT_EQ(refusal(5, 3, 2), "--frame-range 3:2: LAST must not be less than FIRST");
    EXPECT_EQ(refusal(5, 2, 5), "--frame-range 2:5 ends past the turntable's last frame, 4 (--frames 5)");
    EXPECT_EQ(refusal(0, 0, 0), "--frame-range 0:0 picks frames of a turntable: give --frames N too");
    api::RenderRequest request{.frames = 3};
    request.next_frame = [] { return std::optional<unsigned>(7); };
    EXPECT_THROW(session.render(scene, request, [](unsigned, api::Image &&) {}), api::RenderError);
}

// The rows split in one process: one session renders bands (render_bands), another
// encodes them (band_source), rendering itself those it is not given; the files are
// the plain render's bytes, with an outline, 4 samples a pixel and a transparent
// background, and a band that does not fit is refused.
TEST(Session, BandsRenderedElsewhereEncodeToThePlainRendersBytes) {
    const api::Scene scene = RandomScene(150, 9).scene(
        R"({"image": {"width": 40, "height": 31, "spp": 4}, "background": "transparent"})");
    const std::string folder = scratch_folder("bands");
    api::RenderOptions options = on(api::Backend::cpu);
    options.band_rows = 4;
    const api::RenderRequest request{.frames = 2, .orbit_degrees = 90, .outline = api::Outline{.width = 1.5}};
    api::Session(options).render_to_files(scene, request, folder + "/plain_%d.png");

    const std::vector<api::BandSpec> plan = api::band_plan(40, 31, options.band_rows);
    ASSERT_EQ(plan.size(), 8u);
    std::vector<api::BandSpec> deck;
    for (unsigned k = 0; k < 2; ++k)
        for (std::size_t i = 0; i < plan.size(); i += 1 + i % 2)  // some bands are left to the encoder
            deck.push_back({k, plan[i].first_row, plan[i].rows});
    std::vector<api::Band> rendered;
    api::Session worker(on(api::Backend::vulkan));
    std::size_t dealt = 0;
    worker.render_bands(
        scene, request, [&]() -> std::optional<api::BandSpec> {
            if (dealt == deck.size()) return std::nullopt;
            return deck[dealt++];
        },
        [&](api::Band &&band) { rendered.push_back(std::move(band)); });
    ASSERT_EQ(rendered.size(), deck.size());

    api::RenderRequest encoded = request;
    unsigned asked = 0;
    encoded.band_source = [&](const api::BandSpec &spec) -> std::optional<api::Band> {
        ++asked;
        for (const api::Band &band : rendered)
            if (band.spec.frame == spec.frame && band.spec.first_row == spec.first_row) return band;
        return std::nullopt;
    };
    api::Session encoder(options);
    encoder.render_to_files(scene, encoded, folder + "/split_%d.png");
    EXPECT_EQ(asked, 2 * plan.size());
    for (unsigned k = 0; k < 2; ++k) {
        const std::string name = "_" + std::to_string(k) + ".png";
        ASSERT_FALSE(file_bytes(folder + "/plain" + name).empty());
        EXPECT_EQ(file_bytes(folder + "/split" + name), file_bytes(folder + "/plain" + name)) << k;
    }
    encoded.band_source = [&](const api::BandSpec &) { return std::optional<api::Band>(rendered.back()); };
    EXPECT_THROW(encoder.render_to_files(scene, encoded, folder + "/wrong_%d.png"), api::RenderError);
    EXPECT_FALSE(std::filesystem::exists(folder + "/wrong_0.png"));
    std::filesystem::remove_all(folder);
}
