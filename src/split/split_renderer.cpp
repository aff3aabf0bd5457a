#include "split/split_renderer.h"

#include <algorithm>
#include <bit>
#include <limits>
#include <thread>
#include <vector>

#include "util/error.h"

namespace cylcast {
namespace {

using kernel::PixelOut;
using kernel::TaskState;

constexpr std::uint64_t kNoHit = std::numeric_limits<std::uint64_t>::max();
// The queries a block of pixels makes at most: 3 MiB of them, so that what a rank
// holds beside its share stays small; the collectives' calls are long enough still.
constexpr std::size_t kBlockQueries = std::size_t(1) << 16;

std::uint32_t bits(float x) { return std::bit_cast<std::uint32_t>(x); }
float real_of(std::uint32_t x) { return std::bit_cast<float>(x); }

// A camera ray's answer as a key whose least over the ranks is the nearest hit, ties
// to the lower index: t >= 0, whose bits order as the floats do (-0 as +0).
std::uint64_t key_of(const PixelOut &answer) {
    if (answer.id == 0) return kNoHit;
    const std::uint32_t t = answer.depth == 0 ? 0u : bits(answer.depth);
    return std::uint64_t(t) << 32 | (answer.id - 1);
}

PixelOut query(const kernel::Ray &ray, std::uint32_t kind, float reach = 0, std::uint32_t skip = 0) {
    PixelOut q{};
    q.color = ray.origin;
    q.normal = ray.dir;
    q.depth = reach;
    q.id = skip;
    q.coverage = kind;
    return q;
}

void set_bit(std::vector<std::uint32_t> &words, std::size_t i) { words[i / 32] |= 1u << (i % 32); }
bool bit(const std::vector<std::uint32_t> &words, std::size_t i) { return (words[i / 32] >> (i % 32) & 1u) != 0; }

}  // namespace

// Pixels [first, first + count) of a band, each with `passes` camera rays (trace.h:
// pass_count) and, for each colour sample that hits, `rays` shadow and occlusion rays.
struct SplitRenderer::Block {
    RowRange rows;
    std::size_t first = 0;
    std::size_t count = 0;
    Frame *out = nullptr;
    std::vector<PixelOut> nearest;       // this share's answers, count * passes
    std::vector<std::uint64_t> keys;     // the least over the ranks
    std::vector<std::uint32_t> hits;     // the winner's t and normal, four words a pass
    std::vector<std::uint32_t> blocked;  // a bit a sample's ray: a walk somewhere met a cylinder
    std::vector<std::uint32_t> colors;   // the owner's colour of each sample, three words
    // Each run's shadow and occlusion rays and their bits (kept, with the rest, from
    // block to block: their memory is touched once).
    std::vector<std::vector<PixelOut>> walks;
    std::vector<std::vector<std::size_t>> walk_bits;

    unsigned px(std::size_t j, const kernel::FrameParams &f) const { return unsigned((first + j) % f.width); }
    unsigned py(std::size_t j, const kernel::FrameParams &f) const {
        return rows.first + unsigned((first + j) / f.width);
    }
};

namespace {

// The task as the kernel has it after pass `pass`'s nearest walk found the hit
// (`hit`: its reordered index + 1, or any non-zero value where another rank owns it).
TaskState hit_task(const kernel::FrameParams &f, unsigned pass, std::uint32_t hit, std::uint64_t key,
                   const std::uint32_t *t_and_normal) {
    TaskState task;
    kernel::start_task(f, task);
    task.pass = pass;
    task.hit = hit;
    task.hit_id = std::uint32_t(key);
    task.hit_t = real_of(t_and_normal[0]);
    task.normal = glm::vec3(real_of(t_and_normal[1]), real_of(t_and_normal[2]), real_of(t_and_normal[3]));
    return task;
}

}  // namespace

SplitRenderer::SplitRenderer(std::unique_ptr<Renderer> inner, api::Exchange &exchange, unsigned threads)
    : inner_(std::move(inner)), exchange_(exchange), threads_(std::max(1u, threads)) {}

SplitRenderer::~SplitRenderer() = default;

std::string SplitRenderer::description() const {
    return inner_->description() + ", scene split over " + std::to_string(exchange_.size()) + " ranks";
}

void SplitRenderer::release_scene() {
    inner_->release_scene();
    scene_ = nullptr;
}

void SplitRenderer::adopt(const DeviceScene &scene) {
    if (scene.frame.mode != kernel::MODE_RAYS) throw std::logic_error("a split scene's frame must be in MODE_RAYS");
    scene_ = &scene;
    image_ = scene.frame;
    image_.mode = kernel::MODE_IMAGE;
    inner_->set_scene(scene);
}

void SplitRenderer::adopt_view(const DeviceScene &scene) {
    scene_ = &scene;
    image_ = scene.frame;
    image_.mode = kernel::MODE_IMAGE;
    inner_->set_view(scene);
}

void SplitRenderer::answer(std::span<kernel::PixelOut> queries) {
    inner_->control.cancel = control.cancel;
    inner_->answer(queries);
}

Frame SplitRenderer::render_rows(RowRange rows) {
    if (scene_ == nullptr) throw RenderError("render_rows before set_scene");
    const kernel::FrameParams &f = image_;
    Frame frame;
    frame.width = f.width;
    frame.height = rows.count;
    frame.first_row = rows.first;
    frame.alpha_samples = f.transparent != 0 ? f.samples : 0;
    frame.pixels.assign(std::size_t(frame.width) * frame.height, PixelOut{});
    // The same on every rank, which must make the same exchanges.
    const std::size_t per_pixel = kernel::pass_count(f) + std::size_t(kernel::sample_count(f)) *
                                                              (f.light_count + f.occlusion_rays);
    const std::size_t block_pixels = std::max<std::size_t>(1, kBlockQueries / per_pixel);
    if (!block_) block_ = std::make_unique<Block>();
    for (std::size_t first = 0; first < frame.pixels.size(); first += block_pixels) {
        Block &block = *block_;
        block.rows = rows;
        block.first = first;
        block.count = std::min(block_pixels, frame.pixels.size() - first);
        block.out = &frame;
        trace_block(block);
        if (control.progress) control.progress(block.count);
    }
    return frame;
}

// The pixels [0, count) in at most `threads` runs, each on a thread of its own:
// run(t, first, end) for t from 0.
std::size_t run_count(unsigned threads, std::size_t count) { return std::clamp<std::size_t>(count / 256, 1, threads); }

template <class Run>
void in_runs(unsigned threads, std::size_t count, Run run) {
    const std::size_t runs = run_count(threads, count);
    std::vector<std::jthread> pool;
    for (std::size_t t = 1; t < runs; ++t) pool.emplace_back(run, t, t * count / runs, (t + 1) * count / runs);
    run(std::size_t(0), std::size_t(0), count / runs);
}

// What the steps of a block read: the frame as an image, the host's copy of the
// share, and the block's sizes.
struct SplitRenderer::Steps {
    const kernel::FrameParams &f;
    const kernel::SceneData data;
    Block &b;
    unsigned passes = kernel::pass_count(f);
    unsigned samples = kernel::sample_count(f);
    unsigned rays = f.light_count + f.occlusion_rays;

    kernel::Ray camera(std::size_t j, unsigned pass) const {
        return kernel::camera_ray_of_pass(f, b.px(j, f), b.py(j, f), pass);
    }
    bool owned(std::size_t i) const { return b.nearest[i].id != 0 && key_of(b.nearest[i]) == b.keys[i]; }
    TaskState task(std::size_t j, unsigned pass, bool mine) const {
        const std::size_t i = j * passes + pass;
        return hit_task(f, pass, mine ? b.nearest[i].coverage : 1u, b.keys[i], &b.hits[4 * i]);
    }

    void camera_queries(std::size_t j0, std::size_t j1) const {
        for (std::size_t j = j0; j < j1; ++j)
            for (unsigned pass = 0; pass < passes; ++pass)
                b.nearest[j * passes + pass] = query(camera(j, pass), kernel::QUERY_NEAREST);
    }

    void owners_hits(std::size_t j0, std::size_t j1) const {
        for (std::size_t i = j0 * passes; i < j1 * passes; ++i) {
            if (!owned(i)) continue;
            const PixelOut &a = b.nearest[i];
            b.hits[4 * i] = bits(a.depth);
            for (int c = 0; c < 3; ++c) b.hits[4 * i + 1 + std::size_t(c)] = bits(a.normal[c]);
        }
    }

    // The shadow and occlusion rays this share walks for pixels [j0, j1), each with its
    // bit: the owner skips its own cylinder, and what blocks itself it decides alone.
    void walks(std::size_t j0, std::size_t j1, std::vector<PixelOut> &out, std::vector<std::size_t> &out_bits) const {
        kernel::TraversalStack stack;
        for (std::size_t j = j0; j < j1; ++j) {
            for (unsigned s = 0; s < samples; ++s) {  // a colour sample's pass is its index
                if (b.keys[j * passes + s] == kNoHit) continue;
                const bool mine = owned(j * passes + s);
                TaskState t = task(j, s, mine);
                const kernel::Ray eye = camera(j, s);
                const glm::vec3 from = kernel::point_at(eye, t.hit_t);
                const std::uint32_t skip = mine ? t.hit : 0u;
                const std::size_t first_bit = (j * samples + s) * rays;
                for (unsigned l = 0; l < f.light_count; ++l) {
                    t.light = l;
                    if (mine) {
                        kernel::start_light(data, stack, f, eye, t);
                    } else {
                        t.cosine = kernel::aim_light(data, stack, eye, t);
                    }
                    if (t.cosine == 0 || f.shadows == 0) continue;
                    out.push_back(query({from, t.walk_dir}, kernel::QUERY_BLOCKED, t.reach, skip));
                    out_bits.push_back(first_bit + l);
                }
                for (unsigned k = 0; k < f.occlusion_rays; ++k) {
                    t.occlusion_ray = k;
                    if (mine) {
                        kernel::start_occlusion_ray(data, stack, f, b.px(j, f), b.py(j, f), eye, t);
                        if (t.cosine == 0) continue;
                    } else {
                        kernel::aim_occlusion_ray(f, b.px(j, f), b.py(j, f), eye, t);
                    }
                    out.push_back(query({from, t.walk_dir}, kernel::QUERY_BLOCKED, t.reach, skip));
                    out_bits.push_back(first_bit + f.light_count + k);
                }
            }
        }
    }

    // The owner's colour of each of its samples, shaded as finish_walk shades it, with
    // every share's verdict on each walk.
    void shade(std::size_t j0, std::size_t j1) const {
        kernel::TraversalStack stack;
        for (std::size_t j = j0; j < j1; ++j) {
            for (unsigned s = 0; s < samples; ++s) {
                if (!owned(j * passes + s)) continue;
                TaskState t = task(j, s, true);
                const kernel::Ray eye = camera(j, s);
                const std::size_t first_bit = (j * samples + s) * rays;
                for (unsigned l = 0; l < f.light_count; ++l) {
                    t.light = l;
                    kernel::start_light(data, stack, f, eye, t);
                    if (t.cosine != 0 && f.shadows != 0 && bit(b.blocked, first_bit + l)) t.cosine = 0;
                    kernel::end_walk(t);
                    kernel::add_light(data, stack, f, eye, t);
                }
                for (unsigned k = 0; k < f.occlusion_rays; ++k) {
                    t.occlusion_ray = k;
                    kernel::start_occlusion_ray(data, stack, f, b.px(j, f), b.py(j, f), eye, t);
                    if (t.cosine != 0 && bit(b.blocked, first_bit + f.light_count + k)) t.cosine = 0;
                    kernel::end_walk(t);
                    t.open_rays += t.cosine != 0 ? 1u : 0u;
                }
                const glm::vec3 color = kernel::sample_color(data, stack, f, t);
                for (int c = 0; c < 3; ++c) b.colors[3 * (j * samples + s) + std::size_t(c)] = bits(color[c]);
            }
        }
    }

    // The pixels, their samples added up in order as the kernel adds them.
    void assemble(std::size_t j0, std::size_t j1) const {
        kernel::TraversalStack stack;
        for (std::size_t j = j0; j < j1; ++j) {
            PixelOut &pixel = b.out->pixels[b.first + j];
            TaskState t;
            kernel::start_task(f, t);
            for (unsigned pass = 0; pass < passes; ++pass) {
                const std::size_t i = j * passes + pass;
                const bool hit = b.keys[i] != kNoHit;
                const std::uint32_t *h = &b.hits[4 * i];
                t.pass = pass;
                t.hit = hit ? 1u : 0u;
                t.hit_id = hit ? std::uint32_t(b.keys[i]) : 0u;
                t.hit_t = hit ? real_of(h[0]) : kernel::UNBOUNDED;
                t.normal = glm::vec3(real_of(h[1]), real_of(h[2]), real_of(h[3]));
                glm::vec3 color(0);
                if (pass < samples && hit) {
                    const std::uint32_t *c = &b.colors[3 * (j * samples + pass)];
                    color = glm::vec3(real_of(c[0]), real_of(c[1]), real_of(c[2]));
                } else if (pass < samples) {
                    color = kernel::sample_color(data, stack, f, t);  // the background
                }
                kernel::record_pass(f, color, t, pixel);
            }
        }
    }
};

void SplitRenderer::trace_block(Block &b) {
    const Steps steps{image_, scene_->data(true), b};
    const std::size_t n = b.count * steps.passes;
    // 1. The nearest hit of every camera ray over all shares.
    b.nearest.resize(n);
    in_runs(threads_, b.count, [&](std::size_t, std::size_t j0, std::size_t j1) { steps.camera_queries(j0, j1); });
    answer(b.nearest);
    b.keys.resize(n);
    std::transform(b.nearest.begin(), b.nearest.end(), b.keys.begin(), key_of);
    exchange_.all_min(b.keys);
    // 2. Its t and normal, from the rank that owns it.
    b.hits.assign(4 * n, 0);
    in_runs(threads_, b.count, [&](std::size_t, std::size_t j0, std::size_t j1) { steps.owners_hits(j0, j1); });
    exchange_.all_or(b.hits);
    // 3. Each colour sample's shadow and occlusion rays, walked on every share.
    b.blocked.assign((b.count * steps.samples * steps.rays + 31) / 32, 0);
    if (steps.rays > 0) {
        b.walks.resize(run_count(threads_, b.count));
        b.walk_bits.resize(b.walks.size());
        in_runs(threads_, b.count, [&](std::size_t t, std::size_t j0, std::size_t j1) {
            b.walks[t].clear();
            b.walk_bits[t].clear();
            steps.walks(j0, j1, b.walks[t], b.walk_bits[t]);
        });
        for (std::size_t t = 0; t < b.walks.size(); ++t) {
            answer(b.walks[t]);
            for (std::size_t w = 0; w < b.walks[t].size(); ++w)
                if (b.walks[t][w].id != 0) set_bit(b.blocked, b.walk_bits[t][w]);
        }
        exchange_.all_or(b.blocked);
    }
    // 4. The owner's colours; 5. every rank's pixels.
    b.colors.assign(3 * b.count * steps.samples, 0);
    in_runs(threads_, b.count, [&](std::size_t, std::size_t j0, std::size_t j1) { steps.shade(j0, j1); });
    exchange_.all_or(b.colors);
    in_runs(threads_, b.count, [&](std::size_t, std::size_t j0, std::size_t j1) { steps.assemble(j0, j1); });
}

void prepare_for_split(DeviceScene &scene) { scene.frame.mode = kernel::MODE_RAYS; }

}  // namespace cylcast
