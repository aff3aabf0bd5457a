#include "render/work_profile.h"

#include <algorithm>
#include <atomic>
#include <thread>

namespace cylcast {
namespace {

// The pixels sampled: 1/kSampledShare of the image, kMostSampled at most; a small
// image, whose render is short whatever share it spends, up to 1/kSmallShare of it
// and kFewestSampled, as fewer tell its rows apart poorly.
std::uint64_t sampled_pixels(unsigned width, unsigned height) {
    const std::uint64_t pixels = std::uint64_t(width) * height;
    const std::uint64_t small = std::min<std::uint64_t>(pixels / WorkProfile::kSmallShare, WorkProfile::kFewestSampled);
    return std::min<std::uint64_t>(std::max(pixels / WorkProfile::kSampledShare, small), WorkProfile::kMostSampled);
}

// The rows sampled, evenly spread and each at the middle of its stretch of rows: as
// many as have kMinColumns each, kSampledRows at most.
std::vector<unsigned> sampled_rows(unsigned height, std::uint64_t pixels) {
    const unsigned count = unsigned(std::min<std::uint64_t>({height, WorkProfile::kSampledRows,
                                                             pixels / WorkProfile::kMinColumns}));
    std::vector<unsigned> rows(count);
    for (unsigned i = 0; i < count; ++i) rows[i] = unsigned((std::uint64_t(2 * i + 1) * height) / (2 * count));
    return rows;
}

unsigned sampled_columns(unsigned width, std::uint64_t pixels, unsigned rows) {
    return unsigned(std::clamp<std::uint64_t>(pixels / rows, 1, width));
}

// A row's work, in proportion: the mean of its sampled pixels.
double sampled_row(const DeviceScene &scene, unsigned row, unsigned columns) {
    const unsigned width = scene.width();
    std::uint64_t sum = 0;
    for (unsigned i = 0; i < columns; ++i) sum += pixel_work(scene, unsigned((std::uint64_t(2 * i + 1) * width) / (2 * columns)), row);
    return double(sum) / double(columns);
}

// Every row's work, linear between the sampled rows and flat beyond the first and last.
std::vector<double> interpolated(const std::vector<unsigned> &rows, const std::vector<double> &work, unsigned height) {
    std::vector<double> out(height);
    std::size_t next = 0;
    for (unsigned r = 0; r < height; ++r) {
        while (next < rows.size() && rows[next] <= r) ++next;
        if (next == 0 || next == rows.size()) {
            out[r] = work[next == 0 ? 0 : rows.size() - 1];
            continue;
        }
        const double t = double(r - rows[next - 1]) / double(rows[next] - rows[next - 1]);
        out[r] = work[next - 1] + t * (work[next] - work[next - 1]);
    }
    return out;
}

}  // namespace

std::uint64_t pixel_work(const DeviceScene &scene, unsigned px, unsigned py) {
    const kernel::SceneData data = scene.data(true);
    kernel::TraversalStack stack;
    kernel::TaskState task;
    kernel::PixelOut pixel{};
    kernel::start_task(scene.frame, task);
    std::uint64_t work = 0;
    while (task.phase != kernel::PHASE_DONE) {
        const unsigned descents = kernel::run_pass(data, stack, scene.frame, px, py, 0, 0xffffffffu, task, pixel) -
                                  kernel::WALK_PASS_OVERHEAD;
        work += descents + WorkProfile::kPassWork;
    }
    return work;
}

WorkProfile::WorkProfile(const std::vector<double> &row_work, unsigned width)
    : width_(std::max(1u, width)), before_(row_work.size() + 1, 0.0) {
    for (std::size_t r = 0; r < row_work.size(); ++r) before_[r + 1] = before_[r] + row_work[r];
}

WorkProfile WorkProfile::sampled(const DeviceScene &scene, unsigned threads) {
    const unsigned width = scene.width(), height = scene.height();
    const std::uint64_t pixels = sampled_pixels(width, height);
    // An image too small for a row of kMinColumns: its pixels are counted.
    if (pixels < kMinColumns) return WorkProfile({}, width);
    const std::vector<unsigned> rows = sampled_rows(height, pixels);
    const unsigned columns = sampled_columns(width, pixels, unsigned(rows.size()));
    std::vector<double> work(rows.size());
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
        for (std::size_t i = next++; i < rows.size(); i = next++) work[i] = sampled_row(scene, rows[i], columns);
    };
    {
        std::vector<std::jthread> pool;
        for (unsigned i = 1; i < std::max(1u, threads); ++i) pool.emplace_back(worker);
        worker();
    }
    return WorkProfile(interpolated(rows, work, height), width);
}

double WorkProfile::share_done(std::uint64_t pixels, std::uint64_t total) const {
    const std::uint64_t height = before_.size() - 1, per_frame = height * width_;
    const double frame_work = before_.back();
    if (pixels >= total) return 1;
    // Nothing to tell the rows apart by, or not frames like this one: pixels.
    if (per_frame == 0 || total % per_frame != 0 || !(frame_work > 0)) return double(pixels) / double(total);
    const std::uint64_t frames = total / per_frame;
    const std::uint64_t frame = pixels / per_frame, within = pixels % per_frame;
    const std::uint64_t row = within / width_;
    const double part = double(within % width_) / double(width_);
    const double done = double(frame) * frame_work + before_[row] + part * (before_[row + 1] - before_[row]);
    return done / (double(frames) * frame_work);
}

}  // namespace cylcast
