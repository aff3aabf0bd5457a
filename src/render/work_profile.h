// How the work of a frame is spread over its rows, for a time left that holds: rows
// through the middle of a molecule cost many times what its edges' rows cost, so the
// share of the rows done is not the share of the work done. A sparse sample of the
// frame's pixels is traced before the render, each pixel's work counted from the
// passes of its task (kernel/trace.h: run_pass, the binary walk; pixel_work below),
// and the rows between the sampled ones interpolated.
#pragma once

#include <cstdint>
#include <vector>

#include "render/frame_setup.h"

namespace cylcast {

// The work of pixel (px, py)'s whole task: each pass of the task's loop (run_pass)
// counted as its descents' steps, node by node, and kPassWork for the rest of it (its
// leaves' tests, the shading). Not the shader's budget, WALK_PASS_OVERHEAD a pass, the
// worst case of a subgroup's leaves, which weighs a ray that misses everything as
// much as one that walks twenty nodes: timed on the CPU, rows of background then go
// twice as fast as that counts.
std::uint64_t pixel_work(const DeviceScene &scene, unsigned px, unsigned py);

class WorkProfile {
public:
    // From the rows' costs: row r of `width` pixels costs `row_work[r]`.
    WorkProfile(const std::vector<double> &row_work, unsigned width);
    // Sampled from `scene`'s frame on `threads` threads: about 1/kSampledShare of the
    // pixels, kMostSampled at most (a small image: up to kFewestSampled, 1/kSmallShare
    // of it at most), in rows of kMinColumns or more, kSampledRows at most. An image
    // too small for one such row is not sampled: its share done is its pixels'.
    static WorkProfile sampled(const DeviceScene &scene, unsigned threads);

    // The share of the work done once the first `pixels` of `total` are done (frames
    // like this one, whole), rows top to bottom and each row left to right, as the
    // renderers take them. Frames past the first are taken to cost what it does.
    double share_done(std::uint64_t pixels, std::uint64_t total) const;

    static constexpr unsigned kSampledRows = 128, kMinColumns = 8, kSampledShare = 256, kMostSampled = 16384;
    static constexpr unsigned kSmallShare = 16, kFewestSampled = 4096;
    static constexpr unsigned kPassWork = 4;  // one step a leaf of the pass (kernel/bvh.h: LEAVES_PER_PASS)

private:
    unsigned width_ = 1;
    std::vector<double> before_;  // before_[r]: the work of the rows above row r; before_.back() the frame's
};

}  // namespace cylcast
