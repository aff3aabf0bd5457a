// The cross-check of `cylcast check`: two renders of one scene compared AOV by AOV,
// a band of rows at a time, with the tolerance that decides whether they agree.
#pragma once

#include <vector>

#include "image/image_diff.h"

namespace cylcast {

// exact: every AOV bit for bit (what lavapipe reaches). gpu: for devices that fuse
// multiply-adds or round division and square root their own way: ids may differ on
// silhouettes only, on at most 0.1% of pixels, and where ids agree at most 0.1% of
// pixels may exceed 2/255 in colour, 1e-4 relative in depth, 1e-3 in normals.
struct Tolerance {
    bool exact = true;
    static constexpr double kFraction = 0.001;
    static constexpr double kColor = 2.0 / 255.0;
    static constexpr double kDepth = 1e-4;
    static constexpr double kNormal = 1e-3;
};

struct AovComparison {
    Aov aov;
    DiffStats stats;
    bool pass;
};

class FrameComparison {
public:
    explicit FrameComparison(Tolerance tolerance) : tolerance_(tolerance) {}

    // The rows to render for `band`: the band and a row of context above and below,
    // for the silhouette test at its edges.
    static RowRange rows_for(RowRange band, unsigned image_height);

    // a and b hold rows_for(band) of the two renders.
    void add(const Frame &a, const Frame &b, RowRange band);

    std::vector<AovComparison> results() const;  // color, id, depth, normal (object is the id's)
    bool pass() const;

private:
    Tolerance tolerance_;
    DiffStats totals_[kAovCount];  // indexed by Aov
};

}  // namespace cylcast
