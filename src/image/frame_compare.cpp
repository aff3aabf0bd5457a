#include "image/frame_compare.h"

#include <algorithm>

namespace cylcast {

RowRange FrameComparison::rows_for(RowRange band, unsigned image_height) {
    unsigned first = band.first > 0 ? band.first - 1 : 0;
    return {first, std::min(image_height, band.first + band.count + 1) - first};
}

void FrameComparison::add(const Frame &a, const Frame &b, RowRange band) {
    std::vector<std::uint32_t> ids_a = frame_ids(a), ids_b = frame_ids(b);
    unsigned first = band.first - a.first_row;
    totals_[int(Aov::id)] += diff_ids(a.width, a.height, ids_a, ids_b, first, band.count);
    // Where ids differ the other AOVs differ of course; count them there only when exact.
    std::vector<std::uint8_t> mask(ids_a.size(), 0);
    for (std::size_t i = std::size_t(first) * a.width; i < std::size_t(first + band.count) * a.width; ++i) {
        mask[i] = tolerance_.exact || ids_a[i] == ids_b[i];
    }
    auto values = [&](Aov aov, double limit, bool relative) {
        double allowed = tolerance_.exact ? 0 : limit;
        totals_[int(aov)] += diff_values(aov_image(a, aov, false), aov_image(b, aov, false), allowed, relative, mask);
    };
    values(Aov::color, Tolerance::kColor, false);
    values(Aov::depth, Tolerance::kDepth, true);
    values(Aov::normal, Tolerance::kNormal, false);
}

std::vector<AovComparison> FrameComparison::results() const {
    std::vector<AovComparison> out;
    for (const AovInfo &info : kAovs) {
        const Aov aov = info.aov;
        if (aov == Aov::object) continue;  // made of the ids on the host: it agrees where they do
        const DiffStats &s = totals_[int(aov)];
        bool pass = tolerance_.exact ? s.different == 0
                                     : s.off_silhouette == 0 &&
                                           double(s.beyond) <= Tolerance::kFraction * double(s.compared);
        out.push_back({aov, s, pass});
    }
    return out;
}

bool FrameComparison::pass() const {
    std::vector<AovComparison> all = results();
    return std::all_of(all.begin(), all.end(), [](const AovComparison &c) { return c.pass; });
}

}  // namespace cylcast
