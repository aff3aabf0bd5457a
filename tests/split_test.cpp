// The scene split (src/split/, include/cylcast/distributed.h) in one process: ranks
// as threads that share an Exchange, each holding a share of the cylinders, give the
// image of one session holding them all, bit for bit, on both backends, for every
// way of dealing the cylinders out: by space (split_scene), every P-th to each rank
// (duplicates and overlaps on different ranks), and all on one rank.
#include <gtest/gtest.h>

#include <barrier>
#include <cstring>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "cylcast/cylcast.h"
#include "session/scene_data.h"
#include "split/share.h"
#include "test_scenes.h"

namespace api = cylcast::api;

namespace {

// Ranks as threads: each collective posts its buffer, waits for every rank, reads the
// others' and waits again before it writes its own.
struct ThreadGroup {
    explicit ThreadGroup(unsigned size) : size(size), barrier(size), posted(size) {}
    unsigned size;
    std::barrier<> barrier;
    std::vector<const void *> posted;
};

class ThreadExchange final : public api::Exchange {
public:
    ThreadExchange(ThreadGroup &group, unsigned rank) : group_(group), rank_(rank) {}
    unsigned rank() const override { return rank_; }
    unsigned size() const override { return group_.size; }
    void all_min(std::span<std::uint64_t> values) override {
        reduce(values, [](std::uint64_t a, std::uint64_t b) { return std::min(a, b); });
    }
    void all_or(std::span<std::uint32_t> values) override {
        reduce(values, [](std::uint32_t a, std::uint32_t b) { return a | b; });
    }
    std::vector<std::byte> all_to_all(const std::vector<std::vector<std::byte>> &to) override {
        group_.posted[rank_] = &to;
        group_.barrier.arrive_and_wait();
        std::vector<std::byte> out;
        for (unsigned q = 0; q < group_.size; ++q) {
            const auto &theirs = (*static_cast<const std::vector<std::vector<std::byte>> *>(group_.posted[q]))[rank_];
            out.insert(out.end(), theirs.begin(), theirs.end());
        }
        for (const auto &bytes : to) sent_ += bytes.size();
        group_.barrier.arrive_and_wait();
        return out;
    }
    std::uint64_t bytes_sent() const override { return sent_; }

private:
    template <class T, class Op>
    void reduce(std::span<T> values, Op op) {
        group_.posted[rank_] = values.data();
        group_.barrier.arrive_and_wait();
        std::vector<T> out(values.begin(), values.end());
        for (unsigned q = 0; q < group_.size; ++q) {
            if (q == rank_) continue;
            const T *theirs = static_cast<const T *>(group_.posted[q]);
            for (std::size_t i = 0; i < out.size(); ++i) out[i] = op(out[i], theirs[i]);
        }
        group_.barrier.arrive_and_wait();
        std::copy(out.begin(), out.end(), values.begin());
        sent_ += values.size_bytes();
    }

    ThreadGroup &group_;
    unsigned rank_;
    std::uint64_t sent_ = 0;
};

api::Scene as_api(cylcast::Scene scene) {
    auto data = std::make_shared<api::Scene::Data>();
    data->scene = std::move(scene);
    data->source = "split";
    return api::Scene(std::move(data));
}

// Every figure feature at once: framed, 4 samples, a transparent background, fog,
// occlusion, highlights, a point light with fall-off beside the directional ones, and
// duplicates of the nearest cylinders (a later index, another colour) that must lose.
cylcast::Scene figure_scene() {
    cylcast::Scene s = cylcast::test::random_scene(240, 24, 40, 30, 7);
    s.has_camera = false;
    s.image.spp = 4;
    s.transparent = true;
    s.fog = {.enabled = true, .automatic = true};
    s.occlusion = {.samples = 3, .distance = 0};
    s.material.specular = 0.4f;
    cylcast::LightDesc point;
    point.positional = true;
    point.position = {2, 3, 9};
    point.falloff = cylcast::Falloff::inverse_square;
    point.color = {40, 40, 40};
    s.lights.push_back(point);
    const std::size_t n = s.cylinders.size();
    for (std::size_t i = n - 6; i < n - 1; ++i) {
        cylcast::CylinderDesc twin = s.cylinders[i];
        twin.color = {0, 1, 0};
        s.cylinders.push_back(twin);
    }
    return s;
}

enum class Deal { by_space, every_pth, one_rank };

// Rank r's share before the render: an index range (split_scene deals it out by space),
// every P-th cylinder, or all of them on rank 0.
cylcast::Scene share_of(const cylcast::Scene &whole, Deal deal, unsigned r, unsigned p) {
    cylcast::Scene share;
    static_cast<cylcast::SceneSettings &>(share) = whole;
    const std::size_t n = whole.cylinders.size();
    for (std::size_t i = 0; i < n; ++i) {
        const bool mine = deal == Deal::by_space ? i * p / n == r : deal == Deal::every_pth ? i % p == r : r == 0;
        if (!mine) continue;
        share.cylinders.push_back(whole.cylinders[i]);
        share.indices.push_back(std::uint32_t(i));
    }
    return share;
}

std::vector<api::Image> render_alone(const cylcast::Scene &whole, api::Backend backend,
                                     const api::RenderRequest &request) {
    api::Session session({.backend = backend, .threads = 1, .validate = true});
    std::vector<api::Image> frames;
    session.render(as_api(whole), request, [&](unsigned, api::Image &&image) { frames.push_back(std::move(image)); });
    session.close();
    return frames;
}

std::vector<api::Image> render_split(const cylcast::Scene &whole, api::Backend backend,
                                     const api::RenderRequest &request, Deal deal, unsigned p) {
    ThreadGroup group(p);
    std::vector<api::Image> frames;
    std::vector<std::thread> ranks;
    for (unsigned r = 0; r < p; ++r) {
        ranks.emplace_back([&, r] {
            ThreadExchange exchange(group, r);
            cylcast::Scene share = share_of(whole, deal, r, p);
            api::Scene scene = deal == Deal::by_space ? api::split_scene(as_api(std::move(share)), exchange) : [&] {
                share.whole = cylcast::whole_scene(share, exchange);
                return as_api(std::move(share));
            }();
            api::Session session({.backend = backend, .threads = 2, .validate = true, .exchange = &exchange});
            session.render(scene, request, [&](unsigned, api::Image &&image) {
                EXPECT_EQ(r, 0u) << "only rank 0 hands frames over";
                frames.push_back(std::move(image));
            });
            session.close();
        });
    }
    for (std::thread &t : ranks) t.join();
    return frames;
}

bool same_bits(const api::Image &a, const api::Image &b) {
    return a.width == b.width && a.height == b.height && a.channels == b.channels && a.ids == b.ids &&
           a.values.size() == b.values.size() &&
           (a.values.empty() || std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float)) == 0);
}

void expect_same_frames(const std::vector<api::Image> &alone, const std::vector<api::Image> &split,
                        const std::string &what) {
    ASSERT_EQ(alone.size(), split.size()) << what;
    for (std::size_t k = 0; k < alone.size(); ++k) EXPECT_TRUE(same_bits(alone[k], split[k])) << what << ", frame " << k;
}

const char *name_of(Deal deal) {
    return deal == Deal::by_space ? "by space" : deal == Deal::every_pth ? "every P-th" : "one rank";
}

void expect_exact(api::Backend backend, const std::vector<unsigned> &ranks, const api::RenderRequest &request,
                  const cylcast::Scene &whole = figure_scene()) {
    const std::vector<api::Image> alone = render_alone(whole, backend, request);
    for (unsigned p : ranks) {
        for (Deal deal : {Deal::by_space, Deal::every_pth, Deal::one_rank}) {
            expect_same_frames(alone, render_split(whole, backend, request, deal, p),
                               std::to_string(p) + " ranks, " + name_of(deal));
        }
    }
}

}  // namespace

TEST(SceneSplit, ConcurrentRanksOnTheCpuMatchOneProcessForEveryDealAndRankCount) {
    expect_exact(api::Backend::cpu, {1, 2, 3, 4}, {});
}

TEST(SceneSplit, ColourWithVulkanMatchesOneProcess) {
    expect_exact(api::Backend::vulkan, {2, 3}, {});
}

TEST(SceneSplit, EveryAovMatchesOneProcess) {
    for (api::Aov aov : {api::Aov::id, api::Aov::depth, api::Aov::normal}) {
        expect_exact(api::Backend::cpu, {3}, {.aov = aov});
    }
}

// Two of every three cylinders pieces of 40 objects, each spread over the shares.
cylcast::Scene objects_scene() {
    cylcast::Scene s = figure_scene();
    for (std::size_t i = 0; i < s.cylinders.size(); ++i)
        if (i % 3 != 2) s.cylinders[i].object = std::uint32_t(i % 40);
    return s;
}

TEST(SceneSplit, ObjectsAndTheirOutlinesMatchOneProcess) {
    expect_exact(api::Backend::cpu, {1, 3}, {.aov = api::Aov::object}, objects_scene());
    expect_exact(api::Backend::cpu, {2}, {.outline = api::Outline{.width = 2}}, objects_scene());
}

TEST(SceneSplit, OutlinedTurntableMatchesOneProcess) {
    expect_exact(api::Backend::cpu, {2}, {.frames = 3, .outline = api::Outline{.width = 2}});
}

TEST(SceneSplit, ByteCountsAreSaidAndEveryCylinderIsDealtOnce) {
    const cylcast::Scene whole = figure_scene();
    constexpr unsigned p = 3;
    ThreadGroup group(p);
    std::vector<std::vector<std::uint32_t>> dealt(p);
    std::vector<std::thread> ranks;
    for (unsigned r = 0; r < p; ++r) {
        ranks.emplace_back([&, r] {
            ThreadExchange exchange(group, r);
            const cylcast::Scene share = cylcast::split_by_space(share_of(whole, Deal::by_space, r, p), exchange);
            dealt[r].assign(share.indices.begin(), share.indices.end());
            EXPECT_GT(exchange.bytes_sent(), 0u);
            ASSERT_TRUE(share.whole.has_value());
            EXPECT_EQ(share.whole->cylinders, whole.cylinders.size());
        });
    }
    for (std::thread &t : ranks) t.join();
    std::vector<std::uint32_t> all;
    for (const auto &d : dealt) {
        EXPECT_TRUE(std::is_sorted(d.begin(), d.end()));
        EXPECT_GT(d.size(), whole.cylinders.size() / p / 2) << "a spatial share is about 1/P of the cylinders";
        all.insert(all.end(), d.begin(), d.end());
    }
    std::sort(all.begin(), all.end());
    ASSERT_EQ(all.size(), whole.cylinders.size());
    for (std::size_t i = 0; i < all.size(); ++i) ASSERT_EQ(all[i], i);
}
