#include "cpu/cpu_renderer.h"

#include <algorithm>
#include <atomic>
#include <span>
#include <thread>

#include "util/error.h"

namespace cylcast {
namespace {

// The trace compiled for three levels of x86-64 and chosen when the program is loaded,
// by what the processor has (GCC's target clones, an ifunc): the same IEEE operations
// in each, none contracted (-ffp-contract=off), so every version gives the same bits;
// AVX2 and AVX-512's encodings took 5% off the trace of 10^6 random cylinders
// (cylcast render --stats). The kernel is inlined whole into each version (INLINE),
// but for the wide walk, which Highway compiles for each target (cpu/wide_walk.cpp),
// called once a ray. Not under ThreadSanitizer: GCC 12
// instruments the clones' resolver, which the loader runs before the sanitizer's
// runtime is set up, and every program then crashes at start.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_THREAD__)
#define CYLCAST_TRACE_VERSIONS [[gnu::target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4")]]
#else
#define CYLCAST_TRACE_VERSIONS
#endif

// Pixels taken sixteen at a time where the scene has the wide layout, their tasks in
// step: each round, the camera rays due are walked together (kernel::walk_wide_packet:
// one packet of 16 with AVX-512, two of 8 with AVX2), sharing each node's fetch and
// box tests, and the shadow and occlusion rays alone, as packets of them, from hits
// far apart, were slower (docs/benchmark.md). Each task then goes on from its walk as
// trace_pixel's does (trace.h: run_pass), so each pixel is the same bits.
constexpr unsigned kPacket = 16;

class PixelPacket {
public:
    [[gnu::always_inline]] PixelPacket(const kernel::SceneData &data, kernel::TraversalStack &stack,
                                       const kernel::FrameParams &frame, unsigned px, unsigned py, unsigned count,
                                       kernel::PixelOut *out)
        : data_(data), stack_(stack), frame_(frame), px_(px), py_(py), count_(count), out_(out) {
        for (unsigned k = 0; k < count_; ++k) kernel::start_task(frame_, task_[k]);
    }

    [[gnu::always_inline]] void trace() {
        while (aim()) {
            walk();
            for (unsigned k = 0; k < count_; ++k) {
                if (!due_[k]) continue;
                kernel::end_walk(task_[k]);
                kernel::finish_walk(data_, stack_, frame_, px_ + k, py_, camera_[k], task_[k], out_[k]);
            }
        }
    }

private:
    // The tasks due in this round, and their rays; false once every task is done. A
    // camera ray of a later pass waits for the others to reach that pass, so that
    // each pass's camera rays are walked in one packet.
    [[gnu::always_inline]] bool aim() {
        unsigned lowest = ~0u;
        for (unsigned k = 0; k < count_; ++k) {
            if (task_[k].phase != kernel::PHASE_DONE) lowest = std::min(lowest, task_[k].pass);
        }
        for (unsigned k = 0; k < count_; ++k) {
            const kernel::TaskState &t = task_[k];
            due_[k] = t.phase != kernel::PHASE_DONE && (t.phase != kernel::PHASE_NEAREST || t.pass == lowest);
            if (!due_[k]) continue;
            camera_[k] = kernel::camera_ray_of_pass(frame_, px_ + k, py_, t.pass);
            ray_[k] = kernel::walked_ray(camera_[k], t);
        }
        return lowest != ~0u;
    }

    // The round's walks: none where a task's is over before it starts (trace.h).
    [[gnu::always_inline]] void walk() {
        kernel::Ray rays[kPacket];
        kernel::TaskState *tasks[kPacket];
        int n = 0;
        for (unsigned k = 0; k < count_; ++k) {
            kernel::TaskState &t = task_[k];
            if (!due_[k] || t.node == kernel::NO_NODE) continue;
            if (t.phase != kernel::PHASE_NEAREST) {
                kernel::walk_wide(data_, stack_, ray_[k], t);
                continue;
            }
            rays[n] = ray_[k];
            tasks[n++] = &t;
        }
        if (n != 0) kernel::walk_wide_packet(data_, stack_, rays, tasks, n);
    }

    const kernel::SceneData &data_;
    kernel::TraversalStack &stack_;
    const kernel::FrameParams &frame_;
    const unsigned px_, py_, count_;
    kernel::PixelOut *out_;
    kernel::TaskState task_[kPacket];
    bool due_[kPacket] = {};
    kernel::Ray camera_[kPacket], ray_[kPacket];
};

// A row, given up early when the render is cancelled: one pixel of a pathological
// scene can take a second, a row of them minutes.
CYLCAST_TRACE_VERSIONS
void trace_row(const DeviceScene &scene, unsigned py, const RenderControl &control, kernel::PixelOut *row) {
    kernel::SceneData data = scene.data();
    kernel::TraversalStack stack;
    if (data.wide != nullptr && scene.frame.mode != kernel::MODE_RAYS) {
        for (unsigned px = 0; px < scene.width() && !control.cancelled(); px += kPacket) {
            PixelPacket(data, stack, scene.frame, px, py, std::min(kPacket, scene.width() - px), row + px).trace();
        }
        return;
    }
    for (unsigned px = 0; px < scene.width() && !control.cancelled(); ++px) {
        kernel::trace_pixel(data, stack, scene.frame, px, py, row[px]);
    }
}

CYLCAST_TRACE_VERSIONS
void trace_queries(const DeviceScene &scene, std::span<kernel::PixelOut> queries) {
    kernel::SceneData data = scene.data();
    kernel::TraversalStack stack;
    for (kernel::PixelOut &query : queries) kernel::trace_query(data, stack, scene.frame, query);
}

}  // namespace

CpuRenderer::CpuRenderer(unsigned threads)
    : threads_(threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

std::string CpuRenderer::description() const {
    return "cpu, " + std::to_string(threads_) + (threads_ == 1 ? " thread" : " threads");
}

Frame CpuRenderer::render_rows(RowRange rows) {
    const DeviceScene &scene = *scene_;
    Frame frame;
    frame.width = scene.width();
    frame.height = rows.count;
    frame.first_row = rows.first;
    frame.alpha_samples = scene.frame.transparent != 0 ? scene.frame.samples : 0;
    frame.pixels.assign(std::size_t(frame.width) * frame.height, kernel::PixelOut{});

    // Rows are handed out one at a time, so an expensive band of the image does not
    // leave the other threads idle. Progress is reported by the calling thread only.
    std::atomic<unsigned> next_row{0};
    std::atomic<unsigned> rows_done{0};
    unsigned rows_reported = 0;
    auto worker = [&](bool reports) {
        for (unsigned y = next_row++; y < frame.height && !control.cancelled(); y = next_row++) {
            trace_row(scene, rows.first + y, control, frame.pixels.data() + std::size_t(y) * frame.width);
            ++rows_done;
            if (reports && control.progress) {
                unsigned done = rows_done.load();
                control.progress(std::uint64_t(done - rows_reported) * frame.width);
                rows_reported = done;
            }
        }
    };
    {
        std::vector<std::jthread> pool;
        for (unsigned i = 1; i < threads_; ++i) pool.emplace_back(worker, false);
        worker(true);
    }  // joined here, before the frame is handed out
    if (control.cancelled()) throw Cancelled();
    if (control.progress && rows_done.load() > rows_reported) {
        control.progress(std::uint64_t(rows_done.load() - rows_reported) * frame.width);
    }
    return frame;
}

// Queries are handed out a block at a time, as rows are.
void CpuRenderer::answer(std::span<kernel::PixelOut> queries) {
    constexpr std::size_t kBlock = 1024;
    const DeviceScene &scene = *scene_;
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t first = next.fetch_add(kBlock); first < queries.size() && !control.cancelled();
             first = next.fetch_add(kBlock)) {
            trace_queries(scene, queries.subspan(first, std::min(kBlock, queries.size() - first)));
        }
    };
    {
        std::vector<std::jthread> pool;
        for (unsigned i = 1; i < threads_; ++i) pool.emplace_back(worker);
        worker();
    }
    if (control.cancelled()) throw Cancelled();
}

}  // namespace cylcast
