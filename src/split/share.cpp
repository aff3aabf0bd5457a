#include "split/share.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <type_traits>
#include <utility>

#include "render/frame_setup.h"
#include "scene/framing.h"

namespace cylcast {
namespace {

// Keys whose order is the doubles' (no NaN; -0 as +0), so that the least over the
// ranks, taken as integers, is the least value; its complement gives the greatest.
std::uint64_t order_key(double x) {
    const std::uint64_t b = std::bit_cast<std::uint64_t>(x == 0 ? 0.0 : x);
    return b >> 63 != 0 ? ~b : b | std::uint64_t(1) << 63;
}

double from_order_key(std::uint64_t k) {
    return std::bit_cast<double>(k >> 63 != 0 ? k & ~(std::uint64_t(1) << 63) : ~k);
}

double all_max(api::Exchange &exchange, double x) {
    std::uint64_t key = ~order_key(x);
    exchange.all_min({&key, 1});
    return from_order_key(~key);
}

// The sum of every rank's count: integers, so the order of addition does not matter.
std::uint64_t total(api::Exchange &exchange, std::uint64_t count) {
    std::vector<std::byte> mine(sizeof count);
    std::memcpy(mine.data(), &count, sizeof count);
    const std::vector<std::byte> all = exchange.all_to_all(std::vector<std::vector<std::byte>>(exchange.size(), mine));
    std::uint64_t sum = 0;
    for (std::size_t at = 0; at + sizeof count <= all.size(); at += sizeof count) {
        std::uint64_t theirs;
        std::memcpy(&theirs, all.data() + at, sizeof theirs);
        sum += theirs;
    }
    return sum;
}

// A cylinder as the ranks send it to each other.
struct Record {
    CylinderDesc cylinder;
    std::uint32_t index;
};
static_assert(std::is_trivially_copyable_v<Record>);

std::uint32_t index_of(const Scene &share, std::size_t i) {
    return share.indices.empty() ? std::uint32_t(i) : share.indices[i];
}

// 10 bits of x in [0, 1), spread to every third bit.
std::uint32_t spread_bits(double x) {
    std::uint32_t v = std::uint32_t(std::clamp(x, 0.0, 0.999999) * 1024.0);
    v = (v | v << 16) & 0x030000ffu;
    v = (v | v << 8) & 0x0300f00fu;
    v = (v | v << 4) & 0x030c30c3u;
    return (v | v << 2) & 0x09249249u;
}

// Where the cylinder's centre lies on a Morton curve through the whole scene's
// bounding cube, then its index: a key that no other cylinder has.
std::uint64_t space_key(const CylinderDesc &c, std::uint32_t index, const BoundingSphere &bounds) {
    const glm::dvec3 u = ((glm::dvec3(c.base) + glm::dvec3(c.top)) * 0.5 - bounds.centre + bounds.radius) /
                         (2 * bounds.radius);
    const std::uint32_t morton = spread_bits(u.x) | spread_bits(u.y) << 1 | spread_bits(u.z) << 2;
    return std::uint64_t(morton) << 32 | index;
}

template <class T>
std::vector<std::byte> as_bytes(const std::vector<T> &values) {
    std::vector<std::byte> out(values.size() * sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), values.data(), out.size());
    return out;
}

template <class T>
std::vector<T> from_bytes(const std::vector<std::byte> &bytes) {
    std::vector<T> out(bytes.size() / sizeof(T));
    if (!out.empty()) std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
    return out;
}

// P - 1 keys that cut every rank's keys into P runs of about the same size: regular
// samples of each rank's sorted keys, gathered by all, sorted, and taken at even steps.
std::vector<std::uint64_t> splitters(const std::vector<std::uint64_t> &sorted, api::Exchange &exchange) {
    constexpr std::size_t kSamples = 64;
    std::vector<std::uint64_t> samples;
    const std::size_t count = std::min(kSamples, sorted.size());
    for (std::size_t k = 0; k < count; ++k) samples.push_back(sorted[k * sorted.size() / count]);
    const std::vector<std::vector<std::byte>> to(exchange.size(), as_bytes(samples));
    std::vector<std::uint64_t> all = from_bytes<std::uint64_t>(exchange.all_to_all(to));
    std::sort(all.begin(), all.end());
    std::vector<std::uint64_t> cuts;
    if (all.empty()) return cuts;
    for (unsigned r = 1; r < exchange.size(); ++r) cuts.push_back(all[r * all.size() / exchange.size()]);
    return cuts;
}

// Each cylinder to the rank whose run holds its key, as records written straight into
// the bytes for that rank; `consumed`, where given (the share's own cylinders, which
// nothing reads after), is freed before the others' arrive.
std::vector<Record> deal(const Scene &share, const std::vector<std::uint64_t> &keys,
                         const std::vector<std::uint64_t> &cuts, api::Exchange &exchange,
                         LargeVector<CylinderDesc> *consumed) {
    std::vector<std::size_t> rank_of(keys.size());
    std::vector<std::size_t> count(exchange.size(), 0);
    for (std::size_t i = 0; i < keys.size(); ++i) {
        rank_of[i] = std::size_t(std::upper_bound(cuts.begin(), cuts.end(), keys[i]) - cuts.begin());
        ++count[rank_of[i]];
    }
    std::vector<std::vector<std::byte>> to(exchange.size());
    for (std::size_t r = 0; r < to.size(); ++r) to[r].reserve(count[r] * sizeof(Record));
    for (std::size_t i = 0; i < keys.size(); ++i) {
        const Record record{share.cylinders[i], index_of(share, i)};
        const auto *bytes = reinterpret_cast<const std::byte *>(&record);
        to[rank_of[i]].insert(to[rank_of[i]].end(), bytes, bytes + sizeof record);
    }
    rank_of = {};
    if (consumed != nullptr) release(*consumed);
    std::vector<std::byte> received = exchange.all_to_all(std::exchange(to, {}));
    return from_bytes<Record>(std::exchange(received, {}));
}

}  // namespace

void all_max(api::Exchange &exchange, std::span<double> values) {
    std::vector<std::uint64_t> keys(values.size());
    for (std::size_t i = 0; i < values.size(); ++i) keys[i] = ~order_key(values[i]);
    exchange.all_min(keys);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = from_order_key(~keys[i]);
}

WholeScene whole_scene(const Scene &share, api::Exchange &exchange) {
    const BoundingBox box = bounding_box(share.cylinders);
    float reach = 0;
    for (const CylinderDesc &c : share.cylinders) reach = std::max(reach, origin_reach(c));
    std::uint64_t keys[7] = {order_key(box.lo.x), order_key(box.lo.y), order_key(box.lo.z), ~order_key(box.hi.x),
                             ~order_key(box.hi.y), ~order_key(box.hi.z), ~order_key(reach)};
    exchange.all_min(keys);
    WholeScene whole;
    whole.cylinders = total(exchange, share.cylinders.size());
    whole.reach = float(from_order_key(~keys[6]));
    BoundingBox all;
    all.lo = {from_order_key(keys[0]), from_order_key(keys[1]), from_order_key(keys[2])};
    all.hi = {from_order_key(~keys[3]), from_order_key(~keys[4]), from_order_key(~keys[5])};
    if (!(all.lo.x <= all.hi.x)) return whole;  // no rank holds a cylinder: bounding_sphere's empty sphere
    const glm::dvec3 centre = all.centre();
    whole.bounds = {centre, all_max(exchange, farthest_from(centre, share.cylinders))};
    return whole;
}

Scene split_by_space(const Scene &share, api::Exchange &exchange, LargeVector<CylinderDesc> *consumed) {
    const WholeScene whole = whole_scene(share, exchange);
    std::vector<std::uint64_t> keys(share.cylinders.size());
    for (std::size_t i = 0; i < keys.size(); ++i) keys[i] = space_key(share.cylinders[i], index_of(share, i), whole.bounds);
    std::vector<std::uint64_t> cuts;
    {
        std::vector<std::uint64_t> sorted = keys;
        std::sort(sorted.begin(), sorted.end());
        cuts = splitters(sorted, exchange);
    }
    std::vector<Record> mine = deal(share, keys, cuts, exchange, consumed);
    keys = {};
    std::sort(mine.begin(), mine.end(), [](const Record &a, const Record &b) { return a.index < b.index; });

    Scene scene;
    static_cast<SceneSettings &>(scene) = share;
    scene.whole = whole;
    scene.cylinders.reserve(mine.size());
    scene.indices.reserve(mine.size());
    for (const Record &r : mine) {
        scene.cylinders.push_back(r.cylinder);
        scene.indices.push_back(r.index);
    }
    return scene;
}

}  // namespace cylcast
