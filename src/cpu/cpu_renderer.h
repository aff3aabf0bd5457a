// The CPU backend: the kernel headers compiled as C++ (kernel::trace_pixel), one
// row of pixels at a time per thread.
#pragma once

#include "render/renderer.h"

namespace cylcast {

class CpuRenderer final : public Renderer {
public:
    explicit CpuRenderer(unsigned threads);  // 0: one per hardware thread
    std::string description() const override;
    bool walks_wide_layout() const override { return true; }
    Frame render_rows(RowRange rows) override;
    void answer(std::span<kernel::PixelOut> queries) override;
    void release_scene() override { scene_ = nullptr; }

private:
    void adopt(const DeviceScene &scene) override { scene_ = &scene; }
    void adopt_view(const DeviceScene &scene) override { scene_ = &scene; }
    unsigned threads_;
    const DeviceScene *scene_ = nullptr;
};

}  // namespace cylcast
