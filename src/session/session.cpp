#include "session/session.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <future>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "session/scene_data.h"
#include "image/frame_compare.h"
#include "image/image_file.h"
#include "image/outline.h"
#include "render/frame_setup.h"
#include "render/resource_limits.h"
#include "render/shape_setup.h"
#include "render/work_profile.h"
#include "scene/framing.h"
#include "scene/scene_writer.h"
#include "scene/warnings.h"
#include "session/backends.h"
#include "session/conversions.h"
#include "session/images.h"
#include "session/objects.h"
#include "split/share.h"
#include "split/split_renderer.h"
#include "util/error.h"
#include "util/output_file.h"
#include "util/stopwatch.h"
#include "util/text.h"
#include "vulkan/vk_context.h"

namespace cylcast::session {

// The renderers a session has made, reused by its later renders: one for each
// backend asked for (automatic's with what it chose), and check's two.
struct RenderSession::Renderers {
    std::unique_ptr<Renderer> asked[3];  // by Backend
    BackendChoice choice[3];
};

namespace {

unsigned thread_count(unsigned threads) {
    return threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
}

// The walk the BVH is shaped for (accel/bvh_builder.h): the renderer's where it is made
// already; else the CPU's unless Vulkan was asked for, as auto, whose choice is made
// beside the build, renders on the CPU backend wherever there is no GPU.
TreeFor tree_for(const Renderer *renderer, Backend asked) {
    if (renderer != nullptr) return renderer->walks_wide_layout() ? TreeFor::wide_walk : TreeFor::binary_walk;
    return asked == Backend::vulkan ? TreeFor::binary_walk : TreeFor::wide_walk;
}

// --view, checked like a scene's numbers.
ViewOptions view_options(const api::View &view) {
    ViewOptions options{.orthographic = view.orthographic, .margin = view.margin};
    check_margin(view.margin);
    if (!view.orbit) return options;
    for (double degrees : *view.orbit) {
        if (!(std::abs(degrees) <= 1e6)) {
            throw InputError("--view must be two angles in degrees, each between -1e6 and 1e6, got " +
                             shortest_text(float(degrees)));
        }
    }
    options.view = glm::dvec2((*view.orbit)[0], (*view.orbit)[1]);
    return options;
}

std::optional<OutlineStyle> outline_style(const api::RenderRequest &request) {
    if (!request.outline) return std::nullopt;
    const api::Outline &o = *request.outline;
    if (!(o.width > 0 && o.width <= api::kMaxOutlineWidth))
        throw InputError("outline width must be greater than 0 and at most 64 pixels, got " + std::to_string(o.width));
    if (request.aov != api::Aov::color) throw InputError("an outline draws on the color AOV only");
    OutlineStyle style{.width = o.width};
    for (int c = 0; c < 3; ++c) {
        if (!(o.color[std::size_t(c)] >= 0 && o.color[std::size_t(c)] <= 1))
            throw InputError("outline color must be linear, each channel between 0 and 1");
        style.color[c] = o.color[std::size_t(c)];
    }
    return style;
}

// What a render holds besides the scene (render/resource_limits.h).
RenderShape shape_of(const api::RenderOptions &options, const api::RenderRequest &request,
                     const api::Scene::Data &data, bool files, bool png, bool consume) {
    const Aov aov = internal(request.aov);
    // Ids are written as 8-bit RGB, and handed over as one integer a pixel.
    const unsigned channels = holds_ids(aov) ? (files ? 3u : 1u) : aov_channels(aov, data.scene.transparent);
    const bool bytes = files && png && aov != Aov::depth;  // a depth PNG is a ramp made of floats
    return {.band_rows = options.band_rows,
            .band_budget = options.exchange != nullptr ? kSplitBandBytes : kRenderBandBytes,
            .bands_held = request.outline ? 3u : 1u,
            .image_channels = channels,
            .image_sample_bytes = bytes ? 1u : 4u,
            .encodes = files,
            .scene_held = !consume,
            .png = files && png,
            .vulkan = options.backend != api::Backend::cpu,
            .vulkan_chunk_pixels = kChunkPixels,
            .wide_layout = options.backend != api::Backend::vulkan,
            .text_bytes = data.report.text_bytes,
            .chunked = data.report.chunked,
            .shapes = needs_shape_records(data.scene.cylinders),
            .threads = thread_count(options.threads)};
}

void check_limits(const api::Scene::Data &data, const SceneSettings &settings, const RenderShape &shape) {
    check_resource_limits(data.source, settings.image, data.scene.cylinders.size(), shape, available_memory());
}

// The run's estimated peak now that the BVH is built.
std::uint64_t estimate_with(RenderShape shape, std::uint64_t cylinders, const ImageDesc &image,
                            const DeviceScene &scene) {
    shape.bvh_nodes = scene.frame.node_count;  // the binary nodes may be gone (add_wide_layout)
    shape.full_shader = scene_features(scene) != 0;
    shape.wide_nodes = scene.wide.nodes.size();
    return estimate_memory(cylinders, image, shape).peak();
}

// The camera of every frame: frame k turned by k * orbit / N about the up axis.
std::vector<CameraDesc> cameras(const SceneSettings &settings, const LargeVector<CylinderDesc> &cylinders,
                                const api::RenderRequest &request, api::Exchange *exchange) {
    ViewOptions view = view_options(request.view);
    if (exchange != nullptr && settings.whole) view.greatest = [exchange](std::span<double> v) { all_max(*exchange, v); };
    const glm::dvec2 start = view.view.value_or(glm::dvec2(0));
    const unsigned count = std::max(1u, request.frames);
    std::vector<CameraDesc> out;
    const auto turned = [&](unsigned k) { return double(k) * request.orbit_degrees / double(count); };
    if (count == 1 || settings.has_camera) {  // a scene's own camera: frame k is the render of its --view
        for (unsigned k = 0; k < count; ++k)
            out.push_back(view_camera(settings, cylinders, view, {start.x + turned(k), start.y}));
        return out;
    }
    // A framed scene: one fit for the whole turntable, frame k the first turned.
    const CameraDesc first = turntable_camera(settings, cylinders, view, start);
    for (unsigned k = 0; k < count; ++k) out.push_back(orbit(first, turned(k), 0));
    return out;
}

double share_done(const api::Progress &progress, const WorkProfile *profile) {
    if (profile != nullptr) return profile->share_done(progress.done, progress.total);
    return progress.total == 0 ? 1.0 : double(progress.done) / double(progress.total);
}

// Hooks a renderer up to the session's progress and cancel token while it renders.
// The work done is weighed by `profile` where there is one, else counted in pixels.
class Attachment {
public:
    Attachment(Renderer &renderer, const api::RenderOptions &options, api::Progress &progress,
               const WorkProfile *profile = nullptr)
        : renderer_(renderer) {
        renderer.control.cancel = options.cancel;
        if (!options.progress) return;
        renderer.control.progress = [&options, &progress, profile](std::uint64_t pixels) {
            progress.done = std::min(progress.total, progress.done + pixels);
            progress.work = share_done(progress, profile);
            options.progress(progress);
        };
    }
    ~Attachment() { renderer_.control = {}; }
    Attachment(const Attachment &) = delete;
    Attachment &operator=(const Attachment &) = delete;

private:
    Renderer &renderer_;
};

// What the report says of the frame rendered.
void describe(api::RenderReport &report, const kernel::FrameParams &frame) {
    report.width = frame.width;
    report.height = frame.height;
    report.samples = kernel::sample_count(frame);
    report.lights = frame.light_count;
    report.cylinders = frame.cylinder_count;
}

// A renderer that may still be running may read the scene's arrays where they lie
// (lavapipe imports them): they go with it, never freed.
void keep_for(const Renderer &renderer, DeviceScene scene) {
    if (!renderer.may_still_be_running()) return;
    static std::mutex lock;
    static auto *kept = new std::vector<DeviceScene>;  // never freed, on purpose, and reachable
    const std::lock_guard<std::mutex> hold(lock);
    kept->push_back(std::move(scene));
}

// What Ctrl-C leaves of a turntable: the frames written before it (in the order
// written), and no partial one.
Cancelled interrupted(const std::string &path, const std::vector<unsigned> &written, std::size_t count) {
    if (written.empty()) return Cancelled();
    const bool run = written.back() - written.front() + 1 == written.size();  // as a range renders them
    return Cancelled("interrupted; " + std::to_string(written.size()) + " of " + std::to_string(count) +
                     " frames written" +
                     (run ? ", " + frame_file_path(path, written.front()) + " to " + frame_file_path(path, written.back())
                          : "") +
                     ", and no partial frame");
}

// The frames of request.frame_range, checked: a turntable's frames first to last.
std::array<unsigned, 2> frame_span(const api::RenderRequest &request) {
    const unsigned count = std::max(1u, request.frames);
    if (!request.frame_range) return {0, count - 1};
    const auto [first, last] = *request.frame_range;
    const std::string given = "--frame-range " + std::to_string(first) + ":" + std::to_string(last);
    if (request.frames == 0) throw InputError(given + " picks frames of a turntable: give --frames N too");
    if (last < first) throw InputError(given + ": LAST must not be less than FIRST");
    if (last >= count) {
        throw InputError(given + " ends past the turntable's last frame, " + std::to_string(count - 1) +
                         " (--frames " + std::to_string(count) + ")");
    }
    return {first, last};
}

// The frames a render makes, in order: every frame, a range of them (a job array's
// share), or those a dealer hands out (the frames split); none where it renders dealt
// bands instead (the rows split).
class FrameOrder {
public:
    FrameOrder(const api::RenderRequest &request, bool bands)
        : deal_(request.next_frame), span_(frame_span(request)), next_(span_[0]), bands_(bands) {}

    std::optional<unsigned> next() {
        if (bands_) return std::nullopt;
        if (!deal_) return next_ <= span_[1] ? std::optional<unsigned>(next_++) : std::nullopt;
        const std::optional<unsigned> k = deal_();
        if (k && (*k < span_[0] || *k > span_[1])) {
            throw RenderError("frame " + std::to_string(*k) + " was dealt, outside the frames rendered, " +
                              std::to_string(span_[0]) + " to " + std::to_string(span_[1]));
        }
        return k;
    }
    // Whether no frame follows k: the last frame is encoded without the scene.
    bool last(unsigned k) const { return !deal_ && k == span_[1]; }
    unsigned count() const { return bands_ ? 0 : span_[1] - span_[0] + 1; }

private:
    std::function<std::optional<unsigned>()> deal_;
    std::array<unsigned, 2> span_;
    unsigned next_;
    bool bands_;
};

// The camera of frame k on the device and its renderer; `shown`, the one they hold.
void show_view(Renderer &renderer, DeviceScene &device, const std::vector<CameraDesc> &views,
               const std::vector<LightDesc> &lights, unsigned k, unsigned &shown) {
    if (k == shown) return;
    set_view(device, views[k], lights);
    renderer.set_view(device);
    shown = k;
}

// The rows split: a band's pixel records as bytes, and back as the Frame the renderer
// would have made of those rows.
std::vector<std::byte> records_of(const Frame &rows) {
    const auto *bytes = reinterpret_cast<const std::byte *>(rows.pixels.data());
    return {bytes, bytes + rows.pixels.size() * kPixelRecordBytes};
}

Frame frame_of(const api::Band &band, const api::BandSpec &spec, const kernel::FrameParams &frame) {
    const std::size_t pixels = std::size_t(frame.width) * spec.rows;
    if (band.spec.frame != spec.frame || band.spec.first_row != spec.first_row || band.spec.rows != spec.rows ||
        band.records.size() != pixels * kPixelRecordBytes) {
        throw RenderError("the band source gave frame " + std::to_string(band.spec.frame) + ", rows " +
                          std::to_string(band.spec.first_row) + "+" + std::to_string(band.spec.rows) + " (" +
                          std::to_string(band.records.size()) + " bytes) for frame " + std::to_string(spec.frame) +
                          ", rows " + std::to_string(spec.first_row) + "+" + std::to_string(spec.rows) + " (" +
                          std::to_string(pixels * kPixelRecordBytes) + " bytes)");
    }
    Frame rows{.width = frame.width, .height = spec.rows, .first_row = spec.first_row,
               .alpha_samples = frame.transparent != 0 ? frame.samples : 0u};
    rows.pixels.resize(pixels);
    std::memcpy(rows.pixels.data(), band.records.data(), band.records.size());
    return rows;
}

// The rows split, on a rank that renders for another: each band dealt, with its
// frame's camera, handed over as records.
void render_dealt_bands(Renderer &renderer, DeviceScene &device, const std::vector<CameraDesc> &views,
                        const std::vector<LightDesc> &lights, const Output &output, unsigned &shown) {
    while (const std::optional<api::BandSpec> spec = output.next_band()) {
        if (spec->frame >= views.size() || spec->rows == 0 || spec->first_row + spec->rows > device.height()) {
            throw RenderError("band of frame " + std::to_string(spec->frame) + ", rows " +
                              std::to_string(spec->first_row) + "+" + std::to_string(spec->rows) +
                              " dealt outside the render's " + std::to_string(views.size()) + " frame(s) of " +
                              std::to_string(device.height()) + " rows");
        }
        show_view(renderer, device, views, lights, spec->frame, shown);
        const Frame rows = renderer.render_rows({spec->first_row, spec->rows});
        output.band({*spec, records_of(rows)});
    }
}

// One frame as the output wants it, band by band; `seen` is set if any pixel hit.
// Outlines are drawn as the bands come in (BandOutliner); the object AOV is made of
// the ids as they come in.
struct FrameMaker {
    const api::RenderRequest &request;
    const std::optional<OutlineStyle> &outline;
    std::span<const std::uint32_t> objects;
    unsigned band_rows;
    std::size_t band_bytes;
    bool png;

    // Band `band` of frame k: from the request's band source (the rows split) if it has
    // it, else rendered here. Either way it counts as progress.
    Frame band_of(Renderer &renderer, const kernel::FrameParams &frame, unsigned k, RowRange band) const {
        const api::BandSpec spec{k, band.first, band.count};
        std::optional<api::Band> given = request.band_source ? request.band_source(spec) : std::nullopt;
        if (!given) return renderer.render_rows(band);
        if (renderer.control.progress) renderer.control.progress(std::uint64_t(frame.width) * band.count);
        return frame_of(*given, spec, frame);
    }

    template <class Append>
    bool bands_of(Renderer &renderer, const kernel::FrameParams &frame, unsigned k, Append append) const {
        bool seen = false;
        std::optional<BandOutliner> outliner;
        if (outline) outliner.emplace(*outline, frame.height);
        for (RowRange band : bands(frame.width, frame.height, band_rows, band_bytes)) {
            Frame rows = band_of(renderer, frame, k, band);
            seen = seen || std::any_of(rows.pixels.begin(), rows.pixels.end(),
                                       [](const kernel::PixelOut &pixel) { return pixel.id != 0; });
            if (outliner) rows = outliner->add(rows);
            if (request.aov == api::Aov::object) show_objects(rows, objects);
            if (rows.height > 0) append(rows);
        }
        return seen;
    }

    Image file_frame(Renderer &renderer, const kernel::FrameParams &frame, unsigned k, bool &seen) const {
        Image image;
        reserve_image(image, std::size_t(frame.width) * frame.height, internal(request.aov), png,
                      frame.transparent != 0);
        seen = bands_of(renderer, frame, k, [&](const Frame &rows) {
            append_rows(image, aov_image(rows, internal(request.aov), png, request.preview));
        });
        return image;
    }

    api::Image api_frame(Renderer &renderer, const kernel::FrameParams &frame, unsigned k, bool &seen) const {
        api::Image image = blank_image(request.aov, frame.width, frame.height, frame.transparent != 0);
        seen = bands_of(renderer, frame, k, [&](const Frame &rows) { append_band(image, rows); });
        return image;
    }
};

}  // namespace

RenderSession::RenderSession(const api::RenderOptions &options)
    : options_(options), registry_(backend_registry(options, logs_)), renderers_(std::make_unique<Renderers>()) {}

RenderSession::~RenderSession() {
    try {
        close();
    } catch (...) {  // a destructor does not throw: close() first to hear of it
    }
}

// A scene split's other ranks see a share: rank 0 speaks for the whole.
bool RenderSession::speaks() const { return options_.exchange == nullptr || options_.exchange->rank() == 0; }

void RenderSession::warn(api::Warning::Kind kind, const std::string &text) const {
    if (!speaks()) return;
    const api::Warning warning{kind, text};
    if (options_.warning) {
        options_.warning(warning);
    } else {
        std::fprintf(stderr, "cylcast: warning: %s\n", text.c_str());
    }
}

void RenderSession::check_cancelled() const {
    if (options_.cancel != nullptr && options_.cancel->load()) throw Cancelled();
}

// The validation layer reports through a callback; a run that drew any message fails.
void RenderSession::check_validation() const {
    if (!validation_wanted(options_)) return;
    const std::size_t messages = logs_.count();
    if (messages > 0) {
        throw RenderError("the Vulkan validation layer reported " + std::to_string(messages) + " message(s)");
    }
}

void RenderSession::close() {
    for (std::unique_ptr<Renderer> &renderer : renderers_->asked) discard(std::move(renderer));
    check_validation();
}

api::RenderReport RenderSession::render(const api::Scene &scene, bool consume, const api::RenderRequest &request,
                                        const Output &output) {
    check_cancelled();
    const api::Scene::Data &data = scene.data();
    const bool files = !output.path.empty();
    const bool turntable = request.frames > 0;
    if (files && speaks() && output.path != checked_output_) check_output(request, output.path);
    const bool png = files && file_format(turntable ? frame_file_path(output.path, 0) : output.path) == FileFormat::png;
    const Aov aov = internal(request.aov);
    std::optional<OutlineStyle> outline = outline_style(request);
    SceneSettings settings = data.scene;
    const RenderShape shape = shape_of(options_, request, data, files, png, consume);
    check_limits(data, settings, shape);
    if (files) check_aov_encoding(aov, png, request.preview, settings.transparent);
    if (aov != Aov::color) keep_centre_rays_only(settings);
    const LargeVector<CylinderDesc> &cylinders = data.scene.cylinders;
    const std::vector<CameraDesc> views = cameras(settings, cylinders, request, options_.exchange);
    float reach = 0;  // the boxes hold every frame's rays
    for (const CameraDesc &camera : views) reach = std::max(reach, ray_origin_reach(camera, settings.image));
    settings.camera = views[0];
    settings.has_camera = true;
    for (const std::string &line : data.warnings_with(likely_mistakes(settings, cylinders, data.source)))
        warn(api::Warning::scene, line);
    const std::vector<LightDesc> lights = settings.lights;
    const ImageDesc image_size = settings.image;
    const std::uint64_t count = cylinders.size();

    api::RenderReport report;
    Stopwatch watch;
    const int slot = int(internal(options_.backend));
    std::unique_ptr<Renderer> renderer = std::move(renderers_->asked[slot]);
    BackendChoice &choice = renderers_->choice[slot];
    // A renderer made on a thread of its own: Vulkan's set-up (0.1-0.3 s) beside the build.
    std::future<std::unique_ptr<Renderer>> made;
    if (!renderer) made = std::async(std::launch::async, [&] { return registry_.make(internal(options_.backend), choice); });
    // Before the cylinders may be consumed.
    const std::vector<std::uint32_t> objects =
        aov == Aov::object || outline ? object_ids(data.scene, options_.exchange) : std::vector<std::uint32_t>{};
    if (outline) outline->objects = objects;
    auto *consumed = consume ? const_cast<LargeVector<CylinderDesc> *>(&cylinders) : nullptr;
    DeviceScene device = prepare_scene(settings, cylinders, data.scene.indices, consumed, options_.threads, false, reach,
                                       tree_for(renderer.get(), internal(options_.backend)));
    // Rows weighed for the time left; a scene split's rank holds a share of the
    // cylinders, and bands handed in are not rendered here, so they count pixels.
    std::optional<WorkProfile> profile;
    if (options_.progress && options_.exchange == nullptr && !request.band_source)
        profile = WorkProfile::sampled(device, thread_count(options_.threads));
    if (made.valid()) renderer = made.get();
    if (!choice.warning.empty()) warn(api::Warning::backend, std::exchange(choice.warning, ""));
    // This device scene is the renderer's alone, and a renderer of the wide layout
    // reads no other.
    if (renderer->walks_wide_layout()) add_wide_layout(device, false);
    if (options_.exchange != nullptr) {
        prepare_for_split(device);
        renderer = std::make_unique<SplitRenderer>(std::move(renderer), *options_.exchange, thread_count(options_.threads));
    }
    report.build_ms = watch.milliseconds();
    check_cancelled();

    report.renderer = renderer->description();
    report.backend_choice = choice.why;
    describe(report, device.frame);
    report.memory_estimate = estimate_with(shape, count, image_size, device);

    const FrameMaker maker{request, outline, objects, options_.band_rows, shape.band_budget, png};
    const kernel::FrameParams frame = device.frame;
    FrameOrder order(request, bool(output.band));
    api::Progress progress{0, std::uint64_t(frame.width) * frame.height * order.count(), 0, unsigned(views.size()),
                           turntable};
    std::vector<unsigned> written;
    try {
        renderer->set_scene(device);
        if (renderer->holds_own_copy()) release_arrays(device);  // the device's copy is the one rendered
        const Attachment attached(*renderer, options_, progress, profile ? &*profile : nullptr);
        if (options_.progress) options_.progress(progress);  // the work begins
        unsigned shown = 0;  // the view the device holds
        while (const std::optional<unsigned> next = order.next()) {
            const unsigned k = *next;
            progress.frame = k;
            show_view(*renderer, device, views, lights, k, shown);
            bool seen = false;
            const bool last = order.last(k);
            std::optional<Image> file;
            std::optional<api::Image> image;
            if (!speaks()) {  // rank 0 keeps the frame
                seen = maker.bands_of(*renderer, frame, k, [](const Frame &) {});
            } else if (files) {
                file = maker.file_frame(*renderer, frame, k, seen);
            } else {
                image = maker.api_frame(*renderer, frame, k, seen);
            }
            if (!seen && frame.cylinder_count > 0) {
                warn(api::Warning::scene, data.source + ": no cylinder is in view" +
                                              (turntable ? " in frame " + std::to_string(k) : ""));
            }
            check_cancelled();  // the renderers look at the token only while they render
            check_validation();
            if (last) {  // the last frame is encoded without the scene
                renderer->release_scene();
                device = DeviceScene{};
            }
            if (!speaks()) {  // its frame is rank 0's, which hands it over
                ++report.frames_written;
                continue;
            }
            if (!files) {
                output.images(k, std::move(*image));
                ++report.frames_written;
                continue;
            }
            Stopwatch write_watch;
            write_image(turntable ? frame_file_path(output.path, k) : output.path, std::move(*file), options_.cancel);
            report.write_ms += write_watch.milliseconds();
            ++report.frames_written;
            written.push_back(k);
        }
        if (output.band) render_dealt_bands(*renderer, device, views, lights, output, shown);
        renderer->release_scene();  // where no last frame did (dealt frames or bands)
    } catch (const Cancelled &) {
        discard(std::move(renderer));  // it has waited for its last submission
        if (!files) throw;
        throw interrupted(output.path, written, order.count());
    } catch (...) {
        keep_for(*renderer, std::move(device));
        discard(std::move(renderer));
        throw;
    }
    if (auto *split = dynamic_cast<SplitRenderer *>(renderer.get())) renderer = split->release_inner();
    renderers_->asked[slot] = std::move(renderer);
    report.render_ms = watch.milliseconds() - report.build_ms - report.write_ms;
    return report;
}

void RenderSession::check_output(const api::RenderRequest &request, const std::string &path) {
    checked_output_.clear();
    frame_span(request);
    const bool png = check_output_path(request.frames > 0 ? frame_file_path(path, 0) : path) == FileFormat::png;
    check_aov_encoding(internal(request.aov), png, request.preview);
    outline_style(request);
    checked_output_ = path;
}

api::CheckResult RenderSession::check(const api::Scene &scene, bool consume, api::Tolerance tolerance,
                                      const api::View &view) {
    check_cancelled();
    if (options_.exchange != nullptr) throw InputError("check compares two backends in one process, not a scene split");
    const api::Scene::Data &data = scene.data();
    SceneSettings settings = data.scene;
    const RenderShape shape{.band_rows = options_.band_rows, .bands_held = 2, .scene_held = !consume, .vulkan = true,
                            .vulkan_chunk_pixels = kChunkPixels, .wide_layout = true,
                            .compares = true, .text_bytes = data.report.text_bytes, .chunked = data.report.chunked,
                            .threads = thread_count(options_.threads)};
    check_limits(data, settings, shape);
    const LargeVector<CylinderDesc> &cylinders = data.scene.cylinders;
    frame_scene(settings, cylinders, view_options(view));
    for (const std::string &line : data.warnings_with(likely_mistakes(settings, cylinders, data.source)))
        warn(api::Warning::scene, line);

    api::CheckResult result;
    Stopwatch watch;
    std::unique_ptr<Renderer> vulkan = std::move(renderers_->asked[int(Backend::vulkan)]);
    std::future<std::unique_ptr<Renderer>> made;
    if (!vulkan) made = std::async(std::launch::async, [&]() -> std::unique_ptr<Renderer> {
        return make_vulkan_for_check(options_, logs_);
    });
    const std::uint64_t count = cylinders.size();  // before they are consumed
    auto *consumed = consume ? const_cast<LargeVector<CylinderDesc> *>(&cylinders) : nullptr;
    DeviceScene device = prepare_scene(settings, cylinders, data.scene.indices, consumed, options_.threads, true, 0);
    if (made.valid()) vulkan = made.get();
    std::unique_ptr<Renderer> cpu = std::move(renderers_->asked[int(Backend::cpu)]);
    if (!cpu) cpu = registry_.make(Backend::cpu, renderers_->choice[int(Backend::cpu)]);
    result.report.build_ms = watch.milliseconds();
    result.report.memory_estimate = estimate_with(shape, count, settings.image, device);
    check_cancelled();
    result.exact = tolerance == api::Tolerance::exact ||
                   (tolerance == api::Tolerance::automatic && vulkan->bit_exact_with_cpu());
    FrameComparison comparison(cylcast::Tolerance{.exact = result.exact});
    try {
        vulkan->set_scene(device);
        cpu->set_scene(device);
        const std::vector<RowRange> checked = bands(device.width(), device.height(), options_.band_rows);
        std::uint64_t rows_rendered = 0;  // the bands overlap by a row, for the silhouettes
        for (RowRange band : checked) rows_rendered += FrameComparison::rows_for(band, device.height()).count;
        api::Progress progress{0, 2 * rows_rendered * device.width()};
        const Attachment vulkan_attached(*vulkan, options_, progress);
        const Attachment cpu_attached(*cpu, options_, progress);
        if (options_.progress) options_.progress(progress);
        for (RowRange band : checked) {
            const RowRange rows = FrameComparison::rows_for(band, device.height());
            Stopwatch band_watch;
            const Frame gpu = vulkan->render_rows(rows);
            result.vulkan_ms += band_watch.milliseconds();
            band_watch.restart();
            const Frame reference = cpu->render_rows(rows);
            result.cpu_ms += band_watch.milliseconds();
            comparison.add(reference, gpu, band);
        }
        vulkan->release_scene();
        cpu->release_scene();
    } catch (...) {
        keep_for(*vulkan, std::move(device));
        discard(std::move(vulkan));
        throw;
    }
    result.vulkan = vulkan->description();
    result.cpu = cpu->description();
    renderers_->asked[int(Backend::vulkan)] = std::move(vulkan);
    renderers_->asked[int(Backend::cpu)] = std::move(cpu);
    check_cancelled();  // during the last band's comparison, which does not look
    check_validation();
    result.pass = comparison.pass();
    for (const AovComparison &r : comparison.results()) {
        result.aovs.push_back({external(r.aov), r.stats.compared, r.stats.identical, r.stats.different,
                               r.stats.max_difference, r.stats.off_silhouette, r.pass});
    }
    result.report.renderer = result.vulkan;
    describe(result.report, device.frame);
    result.report.render_ms = result.vulkan_ms + result.cpu_ms;
    return result;
}

void RenderSession::write_scene(const api::Scene &scene, const api::View &view, const std::filesystem::path &path) {
    check_scene_output_path(path);
    const api::Scene::Data &data = scene.data();
    SceneSettings settings = data.scene;
    RenderShape shape{.text_bytes = data.report.text_bytes, .chunked = data.report.chunked,
                      .threads = thread_count(options_.threads)};
    check_limits(data, settings, shape);
    frame_scene(settings, data.scene.cylinders, view_options(view));
    for (const std::string &line : data.warnings_with(likely_mistakes(settings, data.scene.cylinders, data.source)))
        warn(api::Warning::scene, line);
    check_cancelled();
    write_scene_file(path, settings, data.scene.cylinders, options_.cancel);
}

}  // namespace cylcast::session
