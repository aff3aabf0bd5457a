// The scene split's renderer: this rank holds a share of the cylinders, and a pixel
// is the one process's pixel to the bit. Every rank traces every ray against its
// share, on its own backend (Renderer::answer, kernel/trace.h: ray queries), and the
// Exchange combines the answers, integers only:
//   1. camera rays: the least (t, scene-file index) over the ranks, as 64-bit keys;
//   2. the owner of each winning cylinder gives its hit's t and normal;
//   3. shadow and occlusion rays from each hit are walked on every rank, the owner
//      skipping its own cylinder (and deciding alone whether it blocks itself), and
//      the verdicts are or-ed;
//   4. the owner shades the sample with the kernel's own functions and gives its colour;
//   5. every rank adds the samples up as the kernel does (record_pass).
// A bitwise or where one rank gives a value and the others zeros is that value's
// bits, so nothing is ever summed across ranks.
#pragma once

#include <memory>

#include "cylcast/distributed.h"
#include "render/renderer.h"

namespace cylcast {

class SplitRenderer final : public Renderer {
public:
    // `threads`: the host's share of the work (rays made, pixels shaded) runs on as many.
    SplitRenderer(std::unique_ptr<Renderer> inner, api::Exchange &exchange, unsigned threads);
    std::string description() const override;
    bool walks_wide_layout() const override { return inner_->walks_wide_layout(); }
    bool may_still_be_running() const override { return inner_->may_still_be_running(); }
    bool bit_exact_with_cpu() const override { return inner_->bit_exact_with_cpu(); }
    ~SplitRenderer() override;
    void release_scene() override;
    // The owner shades from the scene's arrays on the host: they must stay.
    bool holds_own_copy() const override { return false; }
    // Every rank's frame holds every pixel.
    Frame render_rows(RowRange rows) override;
    void answer(std::span<kernel::PixelOut> queries) override;
    // The backend it traces with, handed back for reuse.
    std::unique_ptr<Renderer> release_inner() { return std::move(inner_); }

private:
    struct Block;
    struct Steps;
    void adopt(const DeviceScene &scene) override;
    void adopt_view(const DeviceScene &scene) override;
    void trace_block(Block &block);

    std::unique_ptr<Renderer> inner_;
    api::Exchange &exchange_;
    unsigned threads_;
    std::unique_ptr<Block> block_;  // its arrays reused from block to block
    const DeviceScene *scene_ = nullptr;
    kernel::FrameParams image_{};  // the frame as an image (the scene set's is in MODE_RAYS)
};

// The device scene made ready for a SplitRenderer: its frame in MODE_RAYS.
void prepare_for_split(DeviceScene &scene);

}  // namespace cylcast
