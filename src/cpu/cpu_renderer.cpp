#include "cpu/cpu_renderer.h"

#include <algorithm>
#include <atomic>
#include <thread>

namespace cylcast {
namespace {

using kernel::DispatchParams;
using kernel::PixelOut;
using kernel::TraceState;

// One sample of one pixel, in the order the Vulkan backend records its dispatches.
void trace_sample(const DeviceScene &scene, unsigned sample_index, unsigned px, unsigned py, PixelOut &pixel) {
    const kernel::FrameParams &frame = scene.frame;
    kernel::SceneData data = scene.data();
    DispatchParams d{};
    d.sample_index = sample_index;
    d.first = 0;
    d.last = frame.cylinder_count;
    TraceState state{};

    d.stage = kernel::STAGE_NEAREST;
    kernel::run_stage(data, frame, d, px, py, state, pixel);
    if (sample_index != kernel::SAMPLE_CENTRE) {
        d.stage = kernel::STAGE_SHADOW;
        for (d.light = 0; d.light < frame.light_count; ++d.light) {
            kernel::run_stage(data, frame, d, px, py, state, pixel);
        }
    }
    d.stage = kernel::STAGE_RESOLVE;
    kernel::run_stage(data, frame, d, px, py, state, pixel);
}

void trace_row(const DeviceScene &scene, unsigned py, PixelOut *row) {
    unsigned samples = kernel::sample_count(scene.frame);
    for (unsigned px = 0; px < scene.width(); ++px) {
        PixelOut &pixel = row[px];
        for (unsigned s = 0; s < samples; ++s) trace_sample(scene, s, px, py, pixel);
        if (samples > 1) trace_sample(scene, kernel::SAMPLE_CENTRE, px, py, pixel);
    }
}

}  // namespace

CpuRenderer::CpuRenderer(unsigned threads)
    : threads_(threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

std::string CpuRenderer::description() const {
    return "cpu, " + std::to_string(threads_) + (threads_ == 1 ? " thread" : " threads");
}

Frame CpuRenderer::render(const DeviceScene &scene) {
    Frame frame;
    frame.width = scene.width();
    frame.height = scene.height();
    frame.pixels.assign(std::size_t(frame.width) * frame.height, PixelOut{});

    // Rows are handed out one at a time, so an expensive band of the image does not
    // leave the other threads idle.
    std::atomic<unsigned> next_row{0};
    auto worker = [&] {
        for (unsigned y = next_row++; y < frame.height; y = next_row++) {
            trace_row(scene, y, frame.pixels.data() + std::size_t(y) * frame.width);
        }
    };
    {
        std::vector<std::jthread> pool;
        for (unsigned i = 1; i < threads_; ++i) pool.emplace_back(worker);
        worker();
    }  // joined here, before the frame is handed out
    return frame;
}

}  // namespace cylcast
