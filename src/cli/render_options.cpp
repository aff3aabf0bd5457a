#include "cli/render_options.h"

#include <sys/resource.h>

#include <charconv>
#include <chrono>
#include <cstdio>

namespace cylcast {
namespace {

// The largest side a flag may set: the scene file's own limit (scene/scene.h).
constexpr unsigned kMaxImageSide = 16384;

double milliseconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// A whole frame number from 0, all of `text`.
std::optional<unsigned> frame_number(std::string_view text) {
    unsigned n = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), n);
    if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
    return n;
}

}  // namespace

void stop_if_interrupted() {
    if (interrupt_requested().load()) throw api::Cancelled();
}

std::string format_numbers(const std::vector<double> &values) {
    std::string text;
    for (double v : values) {
        char number[32];
        std::snprintf(number, sizeof number, "%g", v);
        text += (text.empty() ? "" : ",") + std::string(number);
    }
    return text;
}

std::string count_of(std::uint64_t n, const std::string &one) {
    return std::to_string(n) + " " + (n == 1 ? one : one + "s");
}

double peak_memory_mb() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024;  // kilobytes on Linux
}

void print_stats(const std::string &prefix, double load_ms, const api::RenderReport &report, double write_ms) {
    std::fprintf(stderr, "%sstats: load %.1f ms, build %.1f ms, render %.1f ms, write %.1f ms, peak %.0f MB, estimate %.0f MB\n",
                 prefix.c_str(), load_ms, report.build_ms, report.render_ms, write_ms, peak_memory_mb(),
                 double(report.memory_estimate) / double(1u << 20));
}

void BarHook::operator()(const api::Progress &p) {
    if (!bar_) bar_ = std::make_unique<ProgressBar>(wanted_);
    if (p.turntable && (!labelled_ || p.frame != frame_)) {
        frame_ = p.frame;
        labelled_ = true;
        bar_->set_label("frame " + std::to_string(p.frame + 1) + "/" + std::to_string(p.frames));
    }
    bar_->update(p);
}

// ---- RenderFlags ----------------------------------------------------------------

void RenderFlags::add_to(CLI::App &cmd) {
    cmd.add_option("scene", scene, "Scene file (.json), molecule (.pdb, .ent, .cif, .mmcif, also .gz), neuron (.swc), "
                   "table of cylinders (.csv, .h5) or tractogram (.tck, .trk)")->required();
    add_input_to(cmd);
    cmd.add_option("--width", input.width, "Override the image width");
    cmd.add_option("--height", input.height, "Override the image height");
    cmd.add_option("--spp", input.spp, "Override the samples per pixel");
    cmd.add_option("--threads", threads, "CPU backend threads (default: all cores)")->check(CLI::Range(1u, 1024u));
    cmd.add_option("--device", device, "Vulkan device index, as listed by `cylcast devices`");
    cmd.add_flag("--validate", validate, "Enable the Khronos validation layer; any message fails the run");
    cmd.add_option("--timeout", timeout, "Longest wait for one GPU submission, seconds")
        ->check(CLI::Range(0.001, 1e6));
    cmd.add_option("--band-rows", band_rows, "Rows rendered at a time (default: as many as fit 16 MiB of pixel records for render, 256 MiB "
                   "for check)")
        ->check(CLI::Range(1u, kMaxImageSide));
    cmd.add_flag("-q,--quiet", quiet, "Print nothing on success, and no progress bar");
    cmd.add_flag("--stats", stats, "Print where the time and memory went, on stderr");
}

void RenderFlags::add_input_to(CLI::App &cmd) {
    cmd.add_option("--format", input.format,
                   "The format of standard input (INPUT -): json (a scene file, the default), csv or swc");
    cmd.add_option("--scene-defaults", input.scene_defaults,
                   "Scene file without cylinders whose keys replace the settings an imported file gets");
    cmd.add_option("--bond-radius", input.molecule.bond_radius, "Molecules: the radius of a bond, in angstroms")
        ->default_str("0.15");
    cmd.add_option("--model", input.molecule.model, "Molecules: which model to show, from 1")->default_str("1");
    cmd.add_flag("--no-hydrogens", [this](std::int64_t) { input.molecule.hydrogens = false; },
                 "Molecules: leave out hydrogen atoms");
    cmd.add_flag("--no-waters", [this](std::int64_t) { input.molecule.waters = false; },
                 "Molecules: leave out water molecules");
    cmd.add_option_function<std::string>(
           "--style",
           [this](const std::string &name) {
               input.molecule.style = name == "sticks"           ? api::MoleculeStyle::sticks
                                      : name == "ball-and-stick" ? api::MoleculeStyle::ball_and_stick
                                                                 : api::MoleculeStyle::licorice;
           },
           "Molecules: licorice (round-ended bonds, smooth at every atom), sticks (flat-capped) or ball-and-stick")
        ->check(CLI::IsMember({"licorice", "sticks", "ball-and-stick"}))
        ->default_str("licorice; ball-and-stick for a crystal");
    cmd.add_option_function<std::vector<int>>(
           "--cells", [this](const std::vector<int> &n) { std::copy(n.begin(), n.end(), input.molecule.cells.begin()); },
           "Crystals: A,B,C, the unit cell repeated A times along a, B along b, C along c (each 1 to 100)")
        ->delimiter(',')
        ->expected(3)
        ->default_str("1,1,1");
    cmd.add_option("--streamline-radius", input.streamlines.radius,
                   "Tractograms (.tck, .trk): the tubes' radius in mm (default: 1/1000 of the bounding box's diagonal)")
        ->check(CLI::Range(0.0, 1e9));
    cmd.add_option("--every", input.streamlines.every, "Tractograms: draw every K-th point of a streamline, and its last")
        ->check(CLI::Range(1u, 1000000u));
    cmd.add_option("--max-streamlines", input.streamlines.max_streamlines,
                   "Tractograms: draw an even sample of at most N streamlines (0: all)");
    cmd.add_option_function<std::vector<double>>(
           "--color",
           [this](const std::vector<double> &rgb) {
               input.streamlines.color = std::array<float, 3>{float(rgb[0]), float(rgb[1]), float(rgb[2])};
           },
           "Tractograms: R,G,B, linear, each in [0, 1], for every streamline (default: by direction)")
        ->delimiter(',')
        ->expected(3)
        ->check(CLI::Range(0.0, 1.0));
    cmd.add_option("--view", view, "AZIMUTH,ELEVATION in degrees: orbit the eye around the target")
        ->delimiter(',')
        ->expected(2);
    cmd.add_flag("--orthographic", orthographic, "Parallel projection (a framed scene, or the camera's view)");
    cmd.add_option("--margin", margin,
                   "A framed scene's margin: the share of the image left empty on each side of the subject, "
                   "0 to below 0.5 (a scene's own camera ignores it)")
        ->default_val(api::View{}.margin);
    cmd.add_flag("--transparent", input.transparent,
                 "A transparent background: an RGBA PNG whose alpha is each pixel's coverage");
}

api::View RenderFlags::view_of() const {
    api::View v{.orthographic = orthographic, .margin = margin};
    if (!view.empty()) v.orbit = std::array<double, 2>{view[0], view[1]};
    return v;
}

api::RenderOptions RenderFlags::options(api::Backend backend, BarHook &bar) const {
    api::RenderOptions o;
    o.backend = backend;
    o.threads = threads;
    o.device = device;
    o.validate = validate;
    o.timeout_seconds = timeout;
    o.band_rows = band_rows;
    o.cancel = &interrupt_requested();
    o.progress = [&bar](const api::Progress &p) { bar(p); };
    o.warning = [quiet = quiet](const api::Warning &w) {
        // A fallback to the CPU is told even with --quiet: the run is not what was asked.
        if (quiet && w.kind != api::Warning::backend) return;
        std::fprintf(stderr, "cylcast: warning: %s\n", w.text.c_str());
    };
    return o;
}

api::Scene RenderFlags::read(double &load_ms) {
    const auto start = std::chrono::steady_clock::now();
    input.threads = threads;
    api::Scene s = api::Scene::load(scene, input);
    load_ms = milliseconds_since(start);
    stop_if_interrupted();
    return s;
}

// ---- RenderCommand --------------------------------------------------------------

CLI::App *RenderCommand::add_to(CLI::App &app) {
    CLI::App *cmd = app.add_subcommand("render", "Render a scene to an image file");
    flags.add_to(*cmd);
    cmd->add_option("-o,--output", output,
                    "Output image: .png (8-bit) or .pfm (32-bit float); with --frames a pattern such as turn_%04d.png")
        ->required();
    std::vector<std::string> aovs;
    for (api::Aov aov : api::all_aovs()) aovs.emplace_back(api::name_of(aov));
    cmd->add_option("--aov", aov_name, "What to write: color, id, depth, normal or object (each pixel's surface: a tube is one; "
                    "depth to a .png: a grey ramp to look at)")
        ->check(CLI::IsMember(aovs));
    cmd->add_flag("--preview", preview,
                  "With --aov id or object: false colours in a .png for people, not ids for programs (a depth .png "
                  "is always a grey ramp)");
    cmd->add_option("--backend", backend_name,
                    "auto (default: Vulkan on a GPU, else the CPU backend, which outruns a CPU's Vulkan), vulkan or cpu")
        ->check(CLI::IsMember({"auto", "vulkan", "cpu"}));
    cmd->add_option("--frames", frames, "A turntable of N frames, the eye turning about the up axis")
        ->check(CLI::Range(1u, 100000u));
    cmd->add_option("--frame-range", frame_range,
                    "FIRST:LAST: only these frames of the turntable (from 0, inclusive), each the bytes it has in the "
                    "whole turntable, for a scheduler's job array");
    cmd->add_option("--orbit", orbit_degrees, "Degrees the turntable turns over its frames (default 360)")
        ->check(CLI::Range(-1e6, 1e6));
    cmd->add_option("--outline", outline_width,
                    "Lines WIDTH pixels across (a fraction fades the rim; at most 64) where the id or the depth "
                    "jumps, drawn over the color AOV");
    cmd->add_option("--outline-color", outline_color, "R,G,B of --outline's lines, linear, each in [0, 1] (default 0,0,0)")
        ->delimiter(',')
        ->expected(3);
    return cmd;
}

api::Backend RenderCommand::backend() const {
    if (backend_name == "cpu") return api::Backend::cpu;
    return backend_name == "vulkan" ? api::Backend::vulkan : api::Backend::automatic;
}

// --outline and --outline-color, checked; none without --outline.
std::optional<api::Outline> RenderCommand::outline(api::Aov aov) const {
    if (!outline_width) {
        if (!outline_color.empty()) throw api::InputError("--outline-color colours the lines of --outline: give --outline WIDTH too");
        return std::nullopt;
    }
    if (!(*outline_width > 0 && *outline_width <= api::kMaxOutlineWidth)) {
        throw api::InputError("--outline must be a width in pixels, greater than 0 and at most " +
                              format_numbers({api::kMaxOutlineWidth}) + ", got " + format_numbers({*outline_width}));
    }
    if (aov != api::Aov::color) {
        throw api::InputError(std::string("--outline draws on the color AOV; the ") + api::name_of(aov) +
                              " AOV is written as rendered: leave --outline out");
    }
    api::Outline style{.width = *outline_width};
    for (std::size_t c = 0; c < outline_color.size(); ++c) {
        if (!(outline_color[c] >= 0 && outline_color[c] <= 1)) {
            throw api::InputError("--outline-color must be R,G,B, linear, each between 0 and 1, got " +
                                  format_numbers(outline_color));
        }
        style.color[c] = float(outline_color[c]);
    }
    return style;
}

// --frame-range FIRST:LAST as numbers; the library checks them against --frames.
std::optional<std::array<unsigned, 2>> RenderCommand::frames_picked() const {
    if (!frame_range) return std::nullopt;
    const std::string &text = *frame_range;
    const std::size_t colon = text.find(':');
    const std::optional<unsigned> first = frame_number(std::string_view(text).substr(0, colon));
    const std::optional<unsigned> last =
        colon == std::string::npos ? std::nullopt : frame_number(std::string_view(text).substr(colon + 1));
    if (!first || !last) {
        throw api::InputError("--frame-range must be FIRST:LAST, two frame numbers from 0 such as 0:99, got '" + text +
                              "'");
    }
    return std::array<unsigned, 2>{*first, *last};
}

api::RenderRequest RenderCommand::request(api::Session &session, bool writes) const {
    api::RenderRequest request;
    request.aov = api::aov_from_name(aov_name);
    request.frames = frames.value_or(0);
    request.frame_range = frames_picked();
    request.orbit_degrees = orbit_degrees;
    request.preview = preview;
    request.view = flags.view_of();
    if (writes) session.check_output(request, output);  // before the load and the render
    request.outline = outline(request.aov);
    return request;
}

void RenderCommand::print_done(const api::RenderReport &report) const {
    if (flags.quiet) return;
    const std::string what = frames ? std::to_string(report.frames_written) + " frames " + output : output;
    std::printf("%s: %ux%u %s, %s, %s, %.1f ms\n", what.c_str(), report.width, report.height, aov_name.c_str(),
                count_of(report.cylinders, "cylinder").c_str(), report.renderer.c_str(), report.render_ms);
}

}  // namespace cylcast
