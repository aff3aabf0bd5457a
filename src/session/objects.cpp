#include "session/objects.h"

#include <algorithm>
#include <limits>

namespace cylcast::session {
namespace {

std::uint32_t index_of(const Scene &scene, std::size_t k) {
    return scene.indices.empty() ? std::uint32_t(k) : scene.indices[k];
}

// The largest object named, + 1, over every share: the least of the complements.
std::uint64_t object_count(const Scene &scene, api::Exchange *exchange) {
    std::uint64_t count = 0;
    for (const CylinderDesc &c : scene.cylinders)
        if (c.object != kOwnObject) count = std::max<std::uint64_t>(count, c.object + 1ull);
    if (exchange == nullptr) return count;
    std::uint64_t least = ~count;
    exchange->all_min({&least, 1});
    return ~least;
}

// The least index among each object's pieces, over every share (none: the largest).
std::vector<std::uint64_t> first_pieces(const Scene &scene, std::uint64_t objects, api::Exchange *exchange) {
    std::vector<std::uint64_t> first(objects, std::numeric_limits<std::uint64_t>::max());
    for (std::size_t k = 0; k < scene.cylinders.size(); ++k) {
        const std::uint32_t object = scene.cylinders[k].object;
        if (object != kOwnObject) first[object] = std::min<std::uint64_t>(first[object], index_of(scene, k));
    }
    if (exchange != nullptr && objects > 0) exchange->all_min(first);
    return first;
}

// Ids of the whole scene, the background's included.
std::size_t id_count(const Scene &scene) {
    if (scene.whole) return std::size_t(scene.whole->cylinders) + 1;
    if (scene.indices.empty()) return scene.cylinders.size() + 1;
    return std::size_t(*std::max_element(scene.indices.begin(), scene.indices.end())) + 2;
}

}  // namespace

std::vector<std::uint32_t> object_ids(const Scene &scene, api::Exchange *exchange) {
    const std::vector<std::uint64_t> first = first_pieces(scene, object_count(scene, exchange), exchange);
    std::vector<std::uint32_t> table(id_count(scene), 0);
    for (std::size_t k = 0; k < scene.cylinders.size(); ++k) {
        const std::uint32_t index = index_of(scene, k), object = scene.cylinders[k].object;
        table[std::size_t(index) + 1] = std::uint32_t((object == kOwnObject ? index : first[object]) + 1);
    }
    // Each share has set its own cylinders' entries and left the others' 0.
    if (exchange != nullptr) exchange->all_or(table);
    return table;
}

void show_objects(Frame &rows, std::span<const std::uint32_t> objects) {
    for (kernel::PixelOut &p : rows.pixels) p.id = p.id < objects.size() ? objects[p.id] : p.id;
}

}  // namespace cylcast::session
