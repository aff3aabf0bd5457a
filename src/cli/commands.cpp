#include "cli/commands.h"

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <thread>
#include <memory>
#include <string>
#include <vector>

#include "cli/progress.h"
#include "image/frame_compare.h"
#include "image/image_file.h"
#include "image/outline.h"
#include "import/import.h"
#include "render/resource_limits.h"
#include "scene/framing.h"
#include "scene/scene_file.h"
#include "scene/scene_writer.h"
#include "scene/warnings.h"
#include "util/error.h"
#include "util/stopwatch.h"
#include "util/text.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast {
namespace {

// CYLCAST_VALIDATE=1 validates every Vulkan run, as if --validate were given: the
// tests set it for every command they run.
bool validation_requested_by_environment() {
    const char *env = std::getenv("CYLCAST_VALIDATE");
    return env != nullptr && std::string(env) == "1";
}

// Ctrl-C during the load or the build, which do not poll, takes effect after them.
void stop_if_interrupted() {
    if (interrupt_requested().load()) throw Cancelled();
}

// Numbers as a flag's message shows them: "1.5,nan,2".
std::string format_numbers(const std::vector<double> &values) {
    std::string text;
    for (double v : values) {
        char number[32];
        std::snprintf(number, sizeof number, "%g", v);
        text += (text.empty() ? "" : ",") + std::string(number);
    }
    return text;
}

// Options shared by the commands that render.
struct RenderFlags {
    std::string scene;
    ImageOverrides overrides;
    InputOptions input;
    std::vector<double> view;  // --view azimuth,elevation
    bool orthographic = false;
    bool transparent = false;
    unsigned threads = 0;
    std::optional<unsigned> device;
    bool validate = false;
    double timeout = 120;
    unsigned band_rows = 0;
    bool quiet = false;
    bool stats = false;
    mutable std::string backend_choice;  // what --backend auto chose, for --stats

    void add_to(CLI::App &cmd) {
        cmd.add_option("scene", scene, "Scene file (.json), molecule (.pdb, .ent, .cif, .mmcif, also .gz), neuron (.swc) "
                       "or table of cylinders (.csv)")->required();
        add_input_to(cmd);
        cmd.add_option("--width", overrides.width, "Override the image width");
        cmd.add_option("--height", overrides.height, "Override the image height");
        cmd.add_option("--spp", overrides.spp, "Override the samples per pixel");
        cmd.add_option("--threads", threads, "CPU backend threads (default: all cores)")->check(CLI::Range(1u, 1024u));
        cmd.add_option("--device", device, "Vulkan device index, as listed by `cylcast devices`");
        cmd.add_flag("--validate", validate, "Enable the Khronos validation layer; any message fails the run");
        cmd.add_option("--timeout", timeout, "Longest wait for one GPU submission, seconds")
            ->check(CLI::Range(0.001, 1e6));
        cmd.add_option("--band-rows", band_rows, "Rows rendered at a time (default: as many as fit 16 MiB of pixel records for render, 256 MiB "
                       "for check)")
            ->check(CLI::Range(1u, unsigned(kMaxImageSide)));
        cmd.add_flag("-q,--quiet", quiet, "Print nothing on success, and no progress bar");
        cmd.add_flag("--stats", stats, "Print where the time and memory went, on stderr");
    }

    // What the input is read with and seen from; also all that convert takes.
    void add_input_to(CLI::App &cmd) {
        cmd.add_option("--scene-defaults", input.scene_defaults,
                       "Scene file without cylinders whose keys replace the settings an imported file gets");
        cmd.add_option("--bond-radius", input.molecule.bond_radius, "Molecules: the radius of a bond, in angstroms")
            ->default_str("0.15");
        cmd.add_option("--model", input.molecule.model, "Molecules: which model to show, from 1")->default_str("1");
        cmd.add_flag("--no-hydrogens", [this](std::int64_t) { input.molecule.hydrogens = false; },
                     "Molecules: leave out hydrogen atoms");
        cmd.add_flag("--no-waters", [this](std::int64_t) { input.molecule.waters = false; },
                     "Molecules: leave out water molecules");
        cmd.add_option("--view", view, "AZIMUTH,ELEVATION in degrees: orbit the eye around the target")
            ->delimiter(',')
            ->expected(2);
        cmd.add_flag("--orthographic", orthographic, "Parallel projection (a framed scene, or the camera's view)");
        cmd.add_flag("--transparent", transparent,
                     "A transparent background: an RGBA PNG whose alpha is each pixel's coverage");
    }

    // --view, checked like a scene's numbers.
    ViewOptions view_options() const {
        ViewOptions options{.orthographic = orthographic};
        if (view.empty()) return options;
        for (double degrees : view) {
            if (!(std::abs(degrees) <= 1e6)) {
                throw InputError("--view must be two angles in degrees, each between -1e6 and 1e6, got " +
                                 format_numbers({degrees}));
            }
        }
        options.view = glm::dvec2(view[0], view[1]);
        return options;
    }

    // One line a likely mistake in a valid scene, unless --quiet.
    void warn(const Scene &s) const {
        if (quiet) return;
        for (const std::string &line : likely_mistakes(s, scene)) std::fprintf(stderr, "cylcast: warning: %s\n", line.c_str());
    }

    // The scene in the camera it is rendered with.
    Scene read_framed(RenderShape &shape, double &load_ms) const {
        Scene s = read(shape, load_ms);
        frame_scene(s, view_options());
        return s;
    }

    RendererOptions options(Backend backend) const {
        RendererOptions o;
        o.backend = backend;
        o.choice = &backend_choice;
        o.threads = threads;
        o.vulkan.device = device;
        o.vulkan.validate = validate || validation_requested_by_environment();
        o.vulkan.timeout_seconds = timeout;
        return o;
    }

    // The scene file read and validated (load_ms), checked against the limits of
    // render/resource_limits.h before anything big is allocated; `shape` is completed
    // with what the load found.
    Scene read(RenderShape &shape, double &load_ms) const {
        Stopwatch watch;
        LoadReport report;
        InputOptions in = input;
        in.parse = {.threads = threads, .report = &report};
        Scene s = load_input(scene, in);
        apply_overrides(s, overrides);
        if (transparent) s.transparent = true;
        shape.band_rows = band_rows;
        shape.text_bytes = report.text_bytes;
        shape.chunked = report.chunked;
        shape.threads = threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
        check_resource_limits(scene, s, shape, available_memory());
        load_ms = watch.milliseconds();
        stop_if_interrupted();
        return s;
    }

    // The scene reduced to the device layout with its BVH (build_ms), while `make`
    // creates the renderers on a thread of their own: Vulkan's set-up (instance,
    // device, pipeline; 0.1-0.3 s) runs beside the build. The Scene is freed as soon
    // as it is reduced; the wide layout is added only for a renderer that walks it.
    template <class Make>
    auto build(Scene scene, Make make, bool wide_layout, double &build_ms, float reach = 0) const {
        auto made = std::async(std::launch::async, make);
        Stopwatch watch;
        DeviceScene device = prepare_scene(std::move(scene), threads, wide_layout, reach);
        build_ms = watch.milliseconds();
        auto renderers = made.get();
        stop_if_interrupted();
        return std::make_pair(std::move(device), std::move(renderers));
    }
};

// Hooks a renderer up to the progress bar and to Ctrl-C while it lives; the renderer
// may outlive the bar (a failed one is kept), so the hook goes with it.
class Attachment {
public:
    Attachment(Renderer &renderer, ProgressBar &bar) : renderer_(renderer) {
        renderer.control.progress = [&bar](std::uint64_t pixels) { bar.add(pixels); };
        renderer.control.cancel = &interrupt_requested();
    }
    ~Attachment() { renderer_.control = {}; }
    Attachment(const Attachment &) = delete;
    Attachment &operator=(const Attachment &) = delete;

private:
    Renderer &renderer_;
};

double peak_memory_mb() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024;  // kilobytes on Linux
}

// The stats line of --stats: the split of the time, the peak, and its estimate with
// the BVH as built, in MiB.
void print_stats(double load_ms, double build_ms, double render_ms, double write_ms, std::uint64_t estimate) {
    std::fprintf(stderr, "stats: load %.1f ms, build %.1f ms, render %.1f ms, write %.1f ms, peak %.0f MB, estimate %.0f MB\n",
                 load_ms, build_ms, render_ms, write_ms, peak_memory_mb(), double(estimate) / double(kMiB));
}

// The run's estimated peak (render/resource_limits.h) now that the BVH is built.
std::uint64_t estimate_with(RenderShape shape, std::uint64_t cylinders, const ImageDesc &image, const DeviceScene &scene) {
    shape.bvh_nodes = scene.nodes.size();
    shape.wide_nodes = scene.wide.nodes.size();
    return estimate_memory(cylinders, image, shape).peak();
}

// The validation layer reports through a callback; a run that drew any message fails.
void check_validation() {
    std::size_t messages = validation_message_count();
    if (messages > 0) {
        throw RenderError("the Vulkan validation layer reported " + std::to_string(messages) + " message(s)");
    }
}

// Runs `work`. A render that failed may have left a submission running on the device
// (one past --timeout): its renderer is then kept, reachable, until the process exits,
// rather than destroyed under the device, which would be undefined.
template <typename R, typename Work>
void keep_on_failure(std::unique_ptr<R> &renderer, Work work) {
    try {
        work();
    } catch (...) {
        static auto *kept = new std::vector<std::unique_ptr<Renderer>>;  // never freed, on purpose
        kept->push_back(std::move(renderer));
        throw;
    }
}

// ---- render ---------------------------------------------------------------------

// -o of a turntable: a printf-style pattern with one integer conversion, %d or %0Nd
// (N of one or two digits); %% is a percent sign. Anything else is refused, so the
// pattern is safe to hand to snprintf.
std::string frame_path(const std::string &pattern, unsigned frame) {
    int conversions = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] != '%') continue;
        if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
            ++i;
            continue;
        }
        std::size_t j = i + 1;
        if (j < pattern.size() && pattern[j] == '0') ++j;
        std::size_t digits = 0;
        while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j])) && digits < 2) ++j, ++digits;
        if (j >= pattern.size() || pattern[j] != 'd') conversions = -100;
        ++conversions;
        i = j;
    }
    if (conversions != 1) {
        throw InputError("-o must hold one frame number such as %04d when --frames is given (%% for a percent sign), got " +
                         pattern);
    }
    char path[4096];
    const int n = std::snprintf(path, sizeof path, pattern.c_str(), frame);
    if (n < 0 || std::size_t(n) >= sizeof path) throw InputError("-o is too long, got " + pattern);
    return path;
}

struct RenderCommand {
    RenderFlags flags;
    std::string output;
    std::string aov_name = "color";
    bool preview = false;
    std::string backend_name = "auto";
    std::optional<unsigned> frames;
    double orbit_degrees = 360;
    std::optional<double> outline_width;
    std::vector<double> outline_color;  // R,G,B

    void add_to(CLI::App &app) {
        CLI::App *cmd = app.add_subcommand("render", "Render a scene to an image file");
        flags.add_to(*cmd);
        cmd->add_option("-o,--output", output,
                        "Output image: .png (8-bit) or .pfm (32-bit float); with --frames a pattern such as turn_%04d.png")
            ->required();
        cmd->add_option("--aov", aov_name, "What to write: color, id, depth or normal (depth to a .png: a grey ramp to look at)")
            ->check(CLI::IsMember({"color", "id", "depth", "normal"}));
        cmd->add_flag("--preview", preview,
                      "With --aov id: false colours in a .png for people, not ids for programs (a depth .png is always a "
                      "grey ramp)");
        cmd->add_option("--backend", backend_name,
                        "auto (default: Vulkan on a GPU, else the CPU backend, which outruns a CPU's Vulkan), vulkan or cpu")
            ->check(CLI::IsMember({"auto", "vulkan", "cpu"}));
        cmd->add_option("--frames", frames, "A turntable of N frames, the eye turning about the up axis")
            ->check(CLI::Range(1u, 100000u));
        cmd->add_option("--orbit", orbit_degrees, "Degrees the turntable turns over its frames (default 360)")
            ->check(CLI::Range(-1e6, 1e6));
        cmd->add_option("--outline", outline_width,
                        "Lines WIDTH pixels across (a fraction fades the rim; at most 64) where the id or the depth "
                        "jumps, drawn over the color AOV");
        cmd->add_option("--outline-color", outline_color, "R,G,B of --outline's lines, linear, each in [0, 1] (default 0,0,0)")
            ->delimiter(',')
            ->expected(3);
        cmd->final_callback([this] { run(); });
    }

    Backend backend() const {
        if (backend_name == "cpu") return Backend::cpu;
        return backend_name == "vulkan" ? Backend::vulkan : Backend::automatic;
    }

    // The camera of every frame: frame k turned by k * orbit / N about the up axis.
    std::vector<CameraDesc> cameras(const Scene &scene) const {
        const ViewOptions view = flags.view_options();
        const glm::dvec2 start = view.view.value_or(glm::dvec2(0));
        const CameraDesc base = base_camera(scene, view.orthographic);
        const unsigned count = frames.value_or(1);
        std::vector<CameraDesc> out;
        for (unsigned k = 0; k < count; ++k)
            out.push_back(orbit(base, start.x + double(k) * orbit_degrees / double(count), start.y));
        return out;
    }

    // --outline and --outline-color, checked; none without --outline.
    std::optional<OutlineStyle> outline_style(Aov aov) const {
        if (!outline_width) {
            if (!outline_color.empty()) throw InputError("--outline-color colours the lines of --outline: give --outline WIDTH too");
            return std::nullopt;
        }
        if (!(*outline_width > 0 && *outline_width <= kMaxOutlineWidth)) {
            throw InputError("--outline must be a width in pixels, greater than 0 and at most " +
                             format_numbers({kMaxOutlineWidth}) + ", got " + format_numbers({*outline_width}));
        }
        if (aov != Aov::color) {
            throw InputError(std::string("--outline draws on the color AOV; the ") + cylcast::aov_name(aov) +
                             " AOV is written as rendered: leave --outline out");
        }
        OutlineStyle style{.width = *outline_width};
        for (std::size_t c = 0; c < outline_color.size(); ++c) {
            if (!(outline_color[c] >= 0 && outline_color[c] <= 1)) {
                throw InputError("--outline-color must be R,G,B, linear, each between 0 and 1, got " +
                                 format_numbers(outline_color));
            }
            style.color[int(c)] = float(outline_color[c]);
        }
        return style;
    }

    std::string path_of(unsigned frame) const { return frames ? frame_path(output, frame) : output; }

    // What Ctrl-C leaves: the frames written before it, and no partial one.
    Cancelled interrupted(unsigned written, std::size_t count) const {
        if (written == 0) return Cancelled();
        return Cancelled("interrupted; " + std::to_string(written) + " of " + std::to_string(count) +
                         " frames written, " + path_of(0) + " to " + path_of(written - 1) + ", and no partial frame");
    }

    // Where a run stands: what it renders, and what it has done so far.
    struct Progress {
        Aov aov = Aov::color;
        bool eight_bit = true;
        std::vector<CameraDesc> views;  // frame k's camera
        std::vector<LightDesc> lights;  // as the scene states them; camera-space ones turn with each view
        std::optional<OutlineStyle> outline;
        double load_ms = 0, build_ms = 0, render_ms = 0, write_ms = 0;
        unsigned written = 0;  // frames
        Stopwatch watch;
    };

    // One frame's pixels as the image --aov asks for; `seen` is set if any pixel hit.
    // Outlines are drawn as the bands come in, each band's rows once the rows below
    // that they look at are in (BandOutliner).
    Image render_image(Renderer &renderer, const kernel::FrameParams &frame, const Progress &p, bool &seen) const {
        Image image;
        image.samples.reserve(std::size_t(frame.width) * frame.height * (p.aov == Aov::depth ? 1 : 3));
        std::optional<BandOutliner> outliner;
        if (p.outline) outliner.emplace(*p.outline, frame.height);
        for (RowRange band : bands(frame.width, frame.height, flags.band_rows, kRenderBandBytes)) {
            Frame rows = renderer.render_rows(band);
            seen = seen || std::any_of(rows.pixels.begin(), rows.pixels.end(),
                                       [](const kernel::PixelOut &pixel) { return pixel.id != 0; });
            if (outliner) rows = outliner->add(rows);
            if (rows.height > 0) append_rows(image, aov_image(rows, p.aov, p.eight_bit, preview));
        }
        return image;
    }

    void write_frame(Progress &p, Image image) const {
        p.watch.restart();
        write_image(path_of(p.written), std::move(image), &interrupt_requested());
        p.write_ms += p.watch.milliseconds();
        ++p.written;
    }

    // Every frame but the last written as it is done; the last one returned, to be
    // written once the renderer and the scene are freed, as a single image is.
    Image render_frames(Renderer &renderer, DeviceScene &scene, Progress &p) const {
        const kernel::FrameParams frame = scene.frame;
        renderer.set_scene(scene);
        if (renderer.holds_own_copy()) release_arrays(scene);  // the device's copy is the one rendered
        ProgressBar bar(std::uint64_t(frame.width) * frame.height * p.views.size(), !flags.quiet);
        Attachment attached(renderer, bar);
        for (unsigned k = 0;; ++k) {
            if (k > 0) {
                set_view(scene, p.views[k], p.lights);
                renderer.set_view(scene);
                p.watch.restart();
            }
            if (frames) bar.set_label("frame " + std::to_string(k + 1) + "/" + std::to_string(p.views.size()));
            bool seen = false;
            Image image = render_image(renderer, frame, p, seen);
            p.render_ms += p.watch.milliseconds();
            if (!seen && frame.cylinder_count > 0 && !flags.quiet) {
                const std::string which = frames ? " in frame " + std::to_string(k) : "";
                std::fprintf(stderr, "cylcast: warning: %s: no cylinder is in view%s\n", flags.scene.c_str(), which.c_str());
            }
            stop_if_interrupted();  // the renderers look at the flag only while they render
            check_validation();
            if (k + 1 == p.views.size()) return image;
            write_frame(p, std::move(image));
        }
    }

    void run() {
        Progress p;
        p.aov = *parse_aov(aov_name);
        p.eight_bit = check_output_path(path_of(0)) == FileFormat::png;
        check_aov_encoding(p.aov, p.eight_bit, preview);  // before the render, not after
        p.outline = outline_style(p.aov);
        // auto may end on the CPU: both its renderers are counted. An outline holds the
        // band, its window with the halos, and the rows outlined.
        RenderShape shape{.band_budget = kRenderBandBytes,
                          .bands_held = p.outline ? 3u : 1u,
                          .image_channels = p.aov == Aov::depth ? 1u : 3u,
                          .png = p.eight_bit,
                          .vulkan = backend() != Backend::cpu,
                          .wide_layout = backend() != Backend::vulkan};
        Scene read = flags.read(shape, p.load_ms);
        check_aov_encoding(p.aov, p.eight_bit, preview, read.transparent);
        if (p.aov != Aov::color) keep_centre_rays_only(read);
        p.views = cameras(read);
        float reach = 0;  // the boxes hold every frame's rays
        for (const CameraDesc &camera : p.views) reach = std::max(reach, ray_origin_reach(camera, read.image));
        read.camera = p.views[0];
        read.has_camera = true;
        flags.warn(read);
        p.lights = read.lights;
        const std::uint64_t cylinders = read.cylinders.size();
        const ImageDesc image_size = read.image;
        p.watch.restart();
        auto [scene, renderer] = flags.build(
            std::move(read), [this] { return make_renderer(flags.options(backend())); }, false, p.build_ms, reach);
        if (renderer->walks_wide_layout()) {
            Stopwatch widen_watch;
            add_wide_layout(scene);
            p.build_ms += widen_watch.milliseconds();
        }
        p.render_ms = -p.build_ms;  // the renderer's set-up beyond the build counts as render
        const std::string description = renderer->description();
        const kernel::FrameParams frame = scene.frame;
        const std::uint64_t estimate = estimate_with(shape, cylinders, image_size, scene);
        try {
            Image last;
            keep_on_failure(renderer, [&] { last = render_frames(*renderer, scene, p); });
            renderer.reset();
            scene = DeviceScene{};  // not needed by the encoding
            write_frame(p, std::move(last));
        } catch (const Cancelled &) {
            throw interrupted(p.written, p.views.size());
        }
        if (!flags.quiet) {
            const std::string what = frames ? std::to_string(p.views.size()) + " frames " + output : output;
            std::printf("%s: %ux%u %s, %s, %s, %.1f ms\n", what.c_str(), frame.width, frame.height, aov_name.c_str(),
                        count_of(frame.cylinder_count, "cylinder").c_str(), description.c_str(), p.render_ms);
        }
        if (!flags.stats) return;
        if (!flags.backend_choice.empty()) std::fprintf(stderr, "stats: %s\n", flags.backend_choice.c_str());
        print_stats(p.load_ms, p.build_ms, p.render_ms, p.write_ms, estimate);
    }
};

// ---- convert --------------------------------------------------------------------

struct ConvertCommand {
    RenderFlags flags;
    std::string output;

    void add_to(CLI::App &app) {
        CLI::App *cmd = app.add_subcommand("convert", "Write the scene an input renders as, as an editable scene file");
        cmd->add_option("input", flags.scene, "Molecule (.pdb, .ent, .cif, .mmcif, also .gz), neuron (.swc), table "
                        "(.csv) or scene file (.json)")->required();
        flags.add_input_to(*cmd);
        cmd->add_option("--width", flags.overrides.width, "Override the image width");
        cmd->add_option("--height", flags.overrides.height, "Override the image height");
        cmd->add_option("--spp", flags.overrides.spp, "Override the samples per pixel");
        cmd->add_flag("-q,--quiet", flags.quiet, "Print nothing on success");
        cmd->add_option("-o,--output", output, "Scene file to write (.json)")->required();
        cmd->final_callback([this] { run(); });
    }

    void run() {
        check_scene_output_path(output);
        RenderShape shape{};
        double load_ms = 0;
        Scene scene = flags.read_framed(shape, load_ms);
        flags.warn(scene);
        stop_if_interrupted();
        write_scene_file(output, scene, &interrupt_requested());
        if (!flags.quiet) std::printf("%s: %s\n", output.c_str(), count_of(scene.cylinders.size(), "cylinder").c_str());
    }
};

// ---- check ----------------------------------------------------------------------

void print_reports(const std::vector<AovComparison> &reports) {
    std::printf("  %-7s %10s %10s %10s %15s\n", "aov", "compared", "identical", "different", "max difference");
    for (const AovComparison &r : reports) {
        // An id differs or not: a largest difference means nothing for it.
        const std::string largest = r.aov == Aov::id ? "-" : [&] {
            char text[32];
            std::snprintf(text, sizeof text, "%.9g", r.stats.max_difference);
            return std::string(text);
        }();
        std::printf("  %-7s %10zu %10zu %10zu %15s", aov_name(r.aov), r.stats.compared, r.stats.identical,
                    r.stats.different, largest.c_str());
        if (r.aov == Aov::id) std::printf("   %zu off silhouettes", r.stats.off_silhouette);
        std::printf("   %s\n", r.pass ? "ok" : "FAIL");
    }
}

struct CheckCommand {
    RenderFlags flags;
    std::string tolerance = "auto";
    int result = kExitOk;

    void add_to(CLI::App &app) {
        CLI::App *cmd = app.add_subcommand("check", "Render with both backends and compare every AOV");
        flags.add_to(*cmd);
        cmd->add_option("--tolerance", tolerance,
                        "exact: bit-identical; gpu: silhouettes and rounding may differ; "
                        "auto (default): exact on lavapipe, gpu on any other device")
            ->check(CLI::IsMember({"auto", "exact", "gpu"}));
        cmd->final_callback([this] { run(); });
    }

    void run() {
        double load_ms = 0, build_ms = 0;
        RenderShape shape{.bands_held = 2, .vulkan = true, .wide_layout = true, .compares = true};
        Scene read = flags.read_framed(shape, load_ms);
        flags.warn(read);
        const std::uint64_t cylinders = read.cylinders.size();
        const ImageDesc image_size = read.image;
        auto make_vulkan = [this] {
            try {
                return std::make_unique<VulkanRenderer>(flags.options(Backend::vulkan).vulkan);
            } catch (const NoDeviceError &e) {
                throw NoDeviceError(std::string("check needs a Vulkan device: ") + e.what());
            }
        };
        auto [scene, vulkan] = flags.build(std::move(read), make_vulkan, true, build_ms);
        std::unique_ptr<Renderer> cpu = make_renderer(flags.options(Backend::cpu));
        const std::uint64_t estimate = estimate_with(shape, cylinders, image_size, scene);
        Tolerance tol;
        tol.exact = tolerance == "exact" || (tolerance == "auto" && vulkan->is_lavapipe());

        // Band by band, so that a 16384x16384 check holds two bands, not two images.
        FrameComparison comparison(tol);
        double gpu_ms = 0, cpu_ms = 0;
        keep_on_failure(vulkan, [&] {
            vulkan->set_scene(scene);
            cpu->set_scene(scene);
            std::vector<RowRange> bands_checked = bands(scene.width(), scene.height(), flags.band_rows);
            std::uint64_t rows_rendered = 0;  // the bands overlap by a row, for the silhouettes
            for (RowRange band : bands_checked) rows_rendered += FrameComparison::rows_for(band, scene.height()).count;
            ProgressBar bar(2 * rows_rendered * scene.width(), !flags.quiet);
            Attachment vulkan_attached(*vulkan, bar);
            Attachment cpu_attached(*cpu, bar);
            for (RowRange band : bands_checked) {
                RowRange rows = FrameComparison::rows_for(band, scene.height());
                Stopwatch watch;
                Frame gpu = vulkan->render_rows(rows);
                gpu_ms += watch.milliseconds();
                watch.restart();
                Frame reference = cpu->render_rows(rows);
                cpu_ms += watch.milliseconds();
                comparison.add(reference, gpu, band);
            }
        });
        std::string gpu_name = vulkan->description();
        vulkan.reset();
        stop_if_interrupted();  // during the last band's comparison, which does not look
        check_validation();

        if (flags.stats) print_stats(load_ms, build_ms, gpu_ms + cpu_ms, 0, estimate);
        std::vector<AovComparison> reports = comparison.results();
        bool pass = comparison.pass();
        result = pass ? kExitOk : kExitDiffers;
        if (flags.quiet && pass) return;
        std::printf("%s: %ux%u, %u spp, %s, %s\n", flags.scene.c_str(), scene.width(), scene.height(),
                    kernel::sample_count(scene.frame), count_of(scene.frame.cylinder_count, "cylinder").c_str(),
                    count_of(scene.frame.light_count, "light").c_str());
        std::printf("  %s (%.1f ms) against %s (%.1f ms), tolerance %s\n", cpu->description().c_str(), cpu_ms,
                    gpu_name.c_str(), gpu_ms, tol.exact ? "exact" : "gpu");
        print_reports(reports);
        std::printf("%s\n", pass ? "agree" : "DIFFER");
    }
};

// ---- diff -----------------------------------------------------------------------

struct DiffCommand {
    std::string first, second, heat;
    bool ids = false;
    double tolerance = 0;
    double max_fraction = 0;
    int result = kExitOk;

    void add_to(CLI::App &app) {
        CLI::App *cmd = app.add_subcommand("diff", "Compare two images of the same size");
        cmd->add_option("a", first, "First image (.png or .pfm)")->required();
        cmd->add_option("b", second, "Second image")->required();
        cmd->add_option("-o,--output", heat, "Write a heat map of the differences (.png)");
        cmd->add_flag("--id", ids, "The images are id AOVs: report differences away from silhouettes");
        cmd->add_option("--tolerance", tolerance, "Largest per-channel difference that counts as equal (file units)")
            ->check(CLI::NonNegativeNumber);
        cmd->add_option("--max-fraction", max_fraction, "Fraction of pixels allowed beyond the tolerance")
            ->check(CLI::Range(0.0, 1.0));
        cmd->final_callback([this] { run(); });
    }

    // An id image's ids, or an InputError naming its file.
    static std::vector<std::uint32_t> ids_of(const Image &image, const std::string &path) {
        try {
            return decode_ids(image);
        } catch (const InputError &e) {
            throw InputError(path + ": " + e.what());
        }
    }

    void run() {
        if (!heat.empty()) check_output_path(heat);
        Image a = read_image(first), b = read_image(second);
        if (a.width != b.width || a.height != b.height) {
            auto size = [](const Image &i) { return std::to_string(i.width) + "x" + std::to_string(i.height); };
            throw InputError(first + " is " + size(a) + " but " + second + " is " + size(b));
        }
        DiffStats s;
        if (ids) {
            s = diff_ids(a.width, a.height, ids_of(a, first), ids_of(b, second));
        } else {
            s = diff_values(a, b, tolerance);
        }
        bool pass = double(s.beyond) <= max_fraction * double(s.compared) && s.off_silhouette == 0;
        if (!heat.empty()) write_image(heat, heat_map(a, b), &interrupt_requested());
        if (ids) {  // an id is the same or another: no difference to measure, no tolerance
            std::printf("compared %zu pixels: %zu identical, %zu with another id (%zu on silhouettes, %zu off them)",
                        s.compared, s.identical, s.different, s.different - s.off_silhouette, s.off_silhouette);
        } else {
            std::printf("compared %zu pixels: %zu identical, %zu different, max difference %.9g, %zu beyond tolerance",
                        s.compared, s.identical, s.different, s.max_difference, s.beyond);
        }
        std::printf("\n%s\n", pass ? "agree" : "DIFFER");
        result = pass ? kExitOk : kExitDiffers;
    }
};

// ---- devices --------------------------------------------------------------------

void list_devices(bool validate) {
    Instance instance(validate || validation_requested_by_environment());
    std::vector<PhysicalDeviceInfo> devices = instance.physical_devices();
    unsigned chosen = default_device(devices);
    for (unsigned i = 0; i < devices.size(); ++i) {
        const PhysicalDeviceInfo &d = devices[i];
        const char *why = d.unusable();
        std::printf("%c %u: %s (%s, Vulkan %u.%u.%u)%s%s%s\n", i == chosen ? '*' : ' ', i, d.name.c_str(),
                    device_type_name(d.type), VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
                    VK_API_VERSION_PATCH(d.api_version), why ? " [unusable: " : "", why ? why : "", why ? "]" : "");
    }
    std::printf("(* the default; pick another with --device N)\n");
}

// Edits (insertions, deletions, substitutions) from a to b.
std::size_t edit_distance(const std::string &a, const std::string &b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        std::size_t diagonal = row[0];
        row[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
            diagonal = up;
        }
    }
    return row[b.size()];
}

// "--widht": one line naming the command's flag nearest to each unknown one, when one
// is within two edits of it.
void suggest_options(const CLI::App &app, int argc, char **argv) {
    if (argc < 2) return;
    const CLI::App *command = nullptr;
    for (const CLI::App *sub : app.get_subcommands([](const CLI::App *) { return true; }))
        if (sub->get_name() == argv[1]) command = sub;
    if (command == nullptr) return;
    std::vector<std::string> known;
    for (const CLI::Option *option : command->get_options())
        for (const std::string &name : option->get_lnames()) known.push_back(name);
    for (int i = 2; i < argc; ++i) {
        std::string word = argv[i];
        if (!word.starts_with("--")) continue;
        word = word.substr(2, word.find('=') - 2);
        if (std::find(known.begin(), known.end(), word) != known.end()) continue;
        const auto nearest = std::min_element(known.begin(), known.end(), [&](const std::string &a, const std::string &b) {
            return edit_distance(word, a) < edit_distance(word, b);
        });
        if (nearest != known.end() && edit_distance(word, *nearest) <= 2)
            std::fprintf(stderr, "cylcast: unknown option --%s; did you mean --%s?\n", word.c_str(), nearest->c_str());
    }
}

int run(int argc, char **argv) {
    CLI::App app{"cylcast: a headless Vulkan compute ray-caster of capped cylinders, cross-checked on the CPU"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "cylcast 1.0.0");
    RenderCommand render;
    CheckCommand check;
    ConvertCommand convert;
    DiffCommand diff;
    render.add_to(app);
    check.add_to(app);
    convert.add_to(app);
    diff.add_to(app);
    bool validate_devices = false;
    CLI::App *devices = app.add_subcommand("devices", "List the Vulkan devices; * marks the default");
    devices->add_flag("--validate", validate_devices, "Enable the Khronos validation layer");
    devices->final_callback([&] { list_devices(validate_devices); });
    try {
        app.parse(argc, argv);
    } catch (const CLI::Success &e) {
        return app.exit(e);
    } catch (const CLI::ParseError &e) {
        suggest_options(app, argc, argv);
        app.exit(e);
        return kExitBadInput;
    }
    check_validation();
    return check.result != kExitOk ? check.result : diff.result;
}

}  // namespace

int run_cli(int argc, char **argv) {
    install_interrupt_handler();
    try {
        return run(argc, argv);
    } catch (const Cancelled &e) {
        std::fprintf(stderr, "cylcast: %s\n", e.what());
        return interrupted_exit_code();
    } catch (const InputError &e) {
        std::fprintf(stderr, "cylcast: %s\n", e.what());
        return kExitBadInput;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "cylcast: error: %s\n", e.what());
        return kExitFailed;
    }
}

}  // namespace cylcast
