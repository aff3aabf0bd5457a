#include "session/session.h"

#include <algorithm>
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
#include "scene/framing.h"
#include "scene/scene_writer.h"
#include "scene/warnings.h"
#include "session/backends.h"
#include "session/conversions.h"
#include "session/images.h"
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

// --view, checked like a scene's numbers.
ViewOptions view_options(const api::View &view) {
    ViewOptions options{.orthographic = view.orthographic};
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
    const unsigned channels = aov == Aov::id ? (files ? 3u : 1u) : aov_channels(aov, data.scene.transparent);
    const bool bytes = files && png && aov != Aov::depth;  // a depth PNG is a ramp made of floats
    return {.band_rows = options.band_rows,
            .band_budget = kRenderBandBytes,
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
            .threads = thread_count(options.threads)};
}

void check_limits(const api::Scene::Data &data, const SceneSettings &settings, const RenderShape &shape) {
    check_resource_limits(data.source, settings.image, data.scene.cylinders.size(), shape, available_memory());
}

// The run's estimated peak now that the BVH is built.
std::uint64_t estimate_with(RenderShape shape, std::uint64_t cylinders, const ImageDesc &image,
                            const DeviceScene &scene) {
    shape.bvh_nodes = scene.nodes.size();
    shape.wide_nodes = scene.wide.nodes.size();
    return estimate_memory(cylinders, image, shape).peak();
}

// The camera of every frame: frame k turned by k * orbit / N about the up axis.
std::vector<CameraDesc> cameras(const SceneSettings &settings, const LargeVector<CylinderDesc> &cylinders,
                                const api::RenderRequest &request) {
    const ViewOptions view = view_options(request.view);
    const glm::dvec2 start = view.view.value_or(glm::dvec2(0));
    const CameraDesc base = base_camera(settings, cylinders, view.orthographic);
    const unsigned count = std::max(1u, request.frames);
    std::vector<CameraDesc> out;
    for (unsigned k = 0; k < count; ++k)
        out.push_back(orbit(base, start.x + double(k) * request.orbit_degrees / double(count), start.y));
    return out;
}

// Hooks a renderer up to the session's progress and cancel token while it renders.
class Attachment {
public:
    Attachment(Renderer &renderer, const api::RenderOptions &options, api::Progress &progress)
        : renderer_(renderer) {
        renderer.control.cancel = options.cancel;
        if (!options.progress) return;
        renderer.control.progress = [&options, &progress](std::uint64_t pixels) {
            progress.done = std::min(progress.total, progress.done + pixels);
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

// What Ctrl-C leaves of a turntable: the frames written before it, and no partial one.
Cancelled interrupted(const std::string &path, unsigned written, std::size_t count) {
    if (written == 0) return Cancelled();
    return Cancelled("interrupted; " + std::to_string(written) + " of " + std::to_string(count) +
                     " frames written, " + frame_file_path(path, 0) + " to " + frame_file_path(path, written - 1) +
                     ", and no partial frame");
}

// One frame as the output wants it, band by band; `seen` is set if any pixel hit.
// Outlines are drawn as the bands come in (BandOutliner).
struct FrameMaker {
    const api::RenderRequest &request;
    const std::optional<OutlineStyle> &outline;
    unsigned band_rows;
    bool png;

    template <class Append>
    bool bands_of(Renderer &renderer, const kernel::FrameParams &frame, Append append) const {
        bool seen = false;
        std::optional<BandOutliner> outliner;
        if (outline) outliner.emplace(*outline, frame.height);
        for (RowRange band : bands(frame.width, frame.height, band_rows, kRenderBandBytes)) {
            Frame rows = renderer.render_rows(band);
            seen = seen || std::any_of(rows.pixels.begin(), rows.pixels.end(),
                                       [](const kernel::PixelOut &pixel) { return pixel.id != 0; });
            if (outliner) rows = outliner->add(rows);
            if (rows.height > 0) append(rows);
        }
        return seen;
    }

    Image file_frame(Renderer &renderer, const kernel::FrameParams &frame, bool &seen) const {
        Image image;
        reserve_image(image, std::size_t(frame.width) * frame.height, internal(request.aov), png,
                      frame.transparent != 0);
        seen = bands_of(renderer, frame, [&](const Frame &rows) {
            append_rows(image, aov_image(rows, internal(request.aov), png, request.preview));
        });
        return image;
    }

    api::Image api_frame(Renderer &renderer, const kernel::FrameParams &frame, bool &seen) const {
        api::Image image = blank_image(request.aov, frame.width, frame.height, frame.transparent != 0);
        seen = bands_of(renderer, frame, [&](const Frame &rows) { append_band(image, rows); });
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
    const std::optional<OutlineStyle> outline = outline_style(request);
    SceneSettings settings = data.scene;
    const RenderShape shape = shape_of(options_, request, data, files, png, consume);
    check_limits(data, settings, shape);
    if (files) check_aov_encoding(aov, png, request.preview, settings.transparent);
    if (aov != Aov::color) keep_centre_rays_only(settings);
    const LargeVector<CylinderDesc> &cylinders = data.scene.cylinders;
    const std::vector<CameraDesc> views = cameras(settings, cylinders, request);
    float reach = 0;  // the boxes hold every frame's rays
    for (const CameraDesc &camera : views) reach = std::max(reach, ray_origin_reach(camera, settings.image));
    settings.camera = views[0];
    settings.has_camera = true;
    for (const std::string &line : likely_mistakes(settings, cylinders, data.source)) warn(api::Warning::scene, line);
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
    auto *consumed = consume ? const_cast<LargeVector<CylinderDesc> *>(&cylinders) : nullptr;
    DeviceScene device = prepare_scene(settings, cylinders, data.scene.indices, consumed, options_.threads, false, reach);
    if (made.valid()) renderer = made.get();
    if (!choice.warning.empty()) warn(api::Warning::backend, std::exchange(choice.warning, ""));
    if (renderer->walks_wide_layout()) add_wide_layout(device);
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

    const FrameMaker maker{request, outline, options_.band_rows, png};
    const kernel::FrameParams frame = device.frame;
    api::Progress progress{0, std::uint64_t(frame.width) * frame.height * views.size(), 0, unsigned(views.size()),
                           turntable};
    try {
        renderer->set_scene(device);
        if (renderer->holds_own_copy()) release_arrays(device);  // the device's copy is the one rendered
        const Attachment attached(*renderer, options_, progress);
        if (options_.progress) options_.progress(progress);  // the work begins
        for (unsigned k = 0; k < views.size(); ++k) {
            progress.frame = k;
            if (k > 0) {
                set_view(device, views[k], lights);
                renderer->set_view(device);
            }
            bool seen = false;
            const bool last = k + 1 == views.size();
            std::optional<Image> file;
            std::optional<api::Image> image;
            if (files) {
                file = maker.file_frame(*renderer, frame, seen);
            } else {
                image = maker.api_frame(*renderer, frame, seen);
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
        }
    } catch (const Cancelled &) {
        discard(std::move(renderer));  // it has waited for its last submission
        if (!files) throw;
        throw interrupted(output.path, report.frames_written, views.size());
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
    for (const std::string &line : likely_mistakes(settings, cylinders, data.source)) warn(api::Warning::scene, line);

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
    for (const std::string &line : likely_mistakes(settings, data.scene.cylinders, data.source))
        warn(api::Warning::scene, line);
    check_cancelled();
    write_scene_file(path, settings, data.scene.cylinders, options_.cancel);
}

}  // namespace cylcast::session
