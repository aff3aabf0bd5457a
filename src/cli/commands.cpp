#include "cli/commands.h"

#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/progress.h"
#include "cylcast/cylcast.h"

// The command line is a client of the public API (include/cylcast/) and of nothing
// else: it turns flags into the API's options, prints what the API reports, and maps
// its exceptions to exit codes. scripts/check-layers.py keeps it so.

namespace cylcast {
namespace {

namespace api = cylcast::api;

// The largest side a flag may set: the scene file's own limit (scene/scene.h).
constexpr unsigned kMaxImageSide = 16384;

// Ctrl-C during the load, which does not poll, takes effect after it.
void stop_if_interrupted() {
    if (interrupt_requested().load()) throw api::Cancelled();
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

std::string count_of(std::uint64_t n, const std::string &one) {
    return std::to_string(n) + " " + (n == 1 ? one : one + "s");
}

double milliseconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double peak_memory_mb() {
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024;  // kilobytes on Linux
}

// The stats line of --stats: the split of the time, the peak, and its estimate, in MiB.
void print_stats(double load_ms, const api::RenderReport &report, double write_ms) {
    std::fprintf(stderr, "stats: load %.1f ms, build %.1f ms, render %.1f ms, write %.1f ms, peak %.0f MB, estimate %.0f MB\n",
                 load_ms, report.build_ms, report.render_ms, write_ms, peak_memory_mb(),
                 double(report.memory_estimate) / double(1u << 20));
}

// The progress bar, made on the first report, when the total is known.
class BarHook {
public:
    explicit BarHook(bool wanted) : wanted_(wanted) {}
    void operator()(const api::Progress &p) {
        if (!bar_) bar_ = std::make_unique<ProgressBar>(p.total, wanted_);
        if (p.turntable && (!labelled_ || p.frame != frame_)) {
            frame_ = p.frame;
            labelled_ = true;
            bar_->set_label("frame " + std::to_string(p.frame + 1) + "/" + std::to_string(p.frames));
        }
        bar_->add(p.done - reported_);
        reported_ = p.done;
    }
    void finish() { bar_.reset(); }

private:
    bool wanted_;
    std::unique_ptr<ProgressBar> bar_;
    std::uint64_t reported_ = 0;
    unsigned frame_ = 0;
    bool labelled_ = false;
};

// Options shared by the commands that render.
struct RenderFlags {
    std::string scene;
    api::LoadOptions input;
    std::vector<double> view;  // --view azimuth,elevation
    bool orthographic = false;
    unsigned threads = 0;
    std::optional<unsigned> device;
    bool validate = false;
    double timeout = 120;
    unsigned band_rows = 0;
    bool quiet = false;
    bool stats = false;

    void add_to(CLI::App &cmd) {
        cmd.add_option("scene", scene, "Scene file (.json), molecule (.pdb, .ent, .cif, .mmcif, also .gz), neuron (.swc) "
                       "or table of cylinders (.csv)")->required();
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
        cmd.add_flag("--transparent", input.transparent,
                     "A transparent background: an RGBA PNG whose alpha is each pixel's coverage");
    }

    api::View view_of() const {
        api::View v{.orthographic = orthographic};
        if (!view.empty()) v.orbit = std::array<double, 2>{view[0], view[1]};
        return v;
    }

    api::RenderOptions options(api::Backend backend, BarHook &bar) const {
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

    // The scene as the flags read it (load_ms), the interrupt looked at after it.
    api::Scene read(double &load_ms) {
        const auto start = std::chrono::steady_clock::now();
        input.threads = threads;
        api::Scene s = api::Scene::load(scene, input);
        load_ms = milliseconds_since(start);
        stop_if_interrupted();
        return s;
    }
};

// ---- render ---------------------------------------------------------------------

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
        std::vector<std::string> aovs;
        for (api::Aov aov : api::all_aovs()) aovs.emplace_back(api::name_of(aov));
        cmd->add_option("--aov", aov_name, "What to write: color, id, depth or normal (depth to a .png: a grey ramp to look at)")
            ->check(CLI::IsMember(aovs));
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

    api::Backend backend() const {
        if (backend_name == "cpu") return api::Backend::cpu;
        return backend_name == "vulkan" ? api::Backend::vulkan : api::Backend::automatic;
    }

    // --outline and --outline-color, checked; none without --outline.
    std::optional<api::Outline> outline(api::Aov aov) const {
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

    void run() {
        api::RenderRequest request;
        request.aov = api::aov_from_name(aov_name);
        request.frames = frames.value_or(0);
        request.orbit_degrees = orbit_degrees;
        request.preview = preview;
        request.view = flags.view_of();
        BarHook bar(!flags.quiet);
        api::Session session(flags.options(backend(), bar));
        session.check_output(request, output);  // before the load and the render
        request.outline = outline(request.aov);
        double load_ms = 0;
        api::Scene scene = flags.read(load_ms);
        const api::RenderReport report = session.render_to_files(std::move(scene), request, output);
        bar.finish();
        session.close();
        if (!flags.quiet) {
            const std::string what = frames ? std::to_string(report.frames_written) + " frames " + output : output;
            std::printf("%s: %ux%u %s, %s, %s, %.1f ms\n", what.c_str(), report.width, report.height, aov_name.c_str(),
                        count_of(report.cylinders, "cylinder").c_str(), report.renderer.c_str(), report.render_ms);
        }
        if (!flags.stats) return;
        if (!report.backend_choice.empty()) std::fprintf(stderr, "stats: %s\n", report.backend_choice.c_str());
        print_stats(load_ms, report, report.write_ms);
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
        cmd->add_option("--width", flags.input.width, "Override the image width");
        cmd->add_option("--height", flags.input.height, "Override the image height");
        cmd->add_option("--spp", flags.input.spp, "Override the samples per pixel");
        cmd->add_flag("-q,--quiet", flags.quiet, "Print nothing on success");
        cmd->add_option("-o,--output", output, "Scene file to write (.json)")->required();
        cmd->final_callback([this] { run(); });
    }

    void run() {
        api::check_scene_output(output);
        double load_ms = 0;
        const api::Scene scene = flags.read(load_ms);
        BarHook bar(false);
        api::Session session(flags.options(api::Backend::cpu, bar));
        session.write_scene(scene, flags.view_of(), output);
        if (!flags.quiet) std::printf("%s: %s\n", output.c_str(), count_of(scene.cylinder_count(), "cylinder").c_str());
    }
};

// ---- check ----------------------------------------------------------------------

void print_reports(const std::vector<api::AovComparison> &reports) {
    std::printf("  %-7s %10s %10s %10s %15s\n", "aov", "compared", "identical", "different", "max difference");
    for (const api::AovComparison &r : reports) {
        // An id differs or not: a largest difference means nothing for it.
        const std::string largest = r.aov == api::Aov::id ? "-" : [&] {
            char text[32];
            std::snprintf(text, sizeof text, "%.9g", r.max_difference);
            return std::string(text);
        }();
        std::printf("  %-7s %10zu %10zu %10zu %15s", api::name_of(r.aov), r.compared, r.identical, r.different,
                    largest.c_str());
        if (r.aov == api::Aov::id) std::printf("   %zu off silhouettes", r.off_silhouette);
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

    api::Tolerance tolerance_of() const {
        if (tolerance == "exact") return api::Tolerance::exact;
        return tolerance == "gpu" ? api::Tolerance::gpu : api::Tolerance::automatic;
    }

    void run() {
        double load_ms = 0;
        api::Scene scene = flags.read(load_ms);
        BarHook bar(!flags.quiet);
        api::Session session(flags.options(api::Backend::vulkan, bar));
        const api::CheckResult r = session.check(std::move(scene), tolerance_of(), flags.view_of());
        bar.finish();
        session.close();
        stop_if_interrupted();  // a check that wrote nothing yet stops on Ctrl-C to the end
        if (flags.stats) print_stats(load_ms, r.report, 0);
        result = r.pass ? kExitOk : kExitDiffers;
        if (flags.quiet && r.pass) return;
        std::printf("%s: %ux%u, %u spp, %s, %s\n", flags.scene.c_str(), r.report.width, r.report.height,
                    r.report.samples, count_of(r.report.cylinders, "cylinder").c_str(),
                    count_of(r.report.lights, "light").c_str());
        std::printf("  %s (%.1f ms) against %s (%.1f ms), tolerance %s\n", r.cpu.c_str(), r.cpu_ms, r.vulkan.c_str(),
                    r.vulkan_ms, r.exact ? "exact" : "gpu");
        print_reports(r.aovs);
        std::printf("%s\n", r.pass ? "agree" : "DIFFER");
    }
};

// ---- diff -----------------------------------------------------------------------

struct DiffCommand {
    std::string first, second;
    api::DiffOptions options;
    double max_fraction = 0;
    int result = kExitOk;

    void add_to(CLI::App &app) {
        CLI::App *cmd = app.add_subcommand("diff", "Compare two images of the same size");
        cmd->add_option("a", first, "First image (.png or .pfm)")->required();
        cmd->add_option("b", second, "Second image")->required();
        cmd->add_option("-o,--output", options.heat_map, "Write a heat map of the differences (.png)");
        cmd->add_flag("--id", options.ids, "The images are id AOVs: report differences away from silhouettes");
        cmd->add_option("--tolerance", options.tolerance, "Largest per-channel difference that counts as equal (file units)")
            ->check(CLI::NonNegativeNumber);
        cmd->add_option("--max-fraction", max_fraction, "Fraction of pixels allowed beyond the tolerance")
            ->check(CLI::Range(0.0, 1.0));
        cmd->final_callback([this] { run(); });
    }

    void run() {
        options.cancel = &interrupt_requested();
        const api::DiffResult s = api::diff_files(first, second, options);
        const bool pass = double(s.beyond) <= max_fraction * double(s.compared) && s.off_silhouette == 0;
        if (options.ids) {  // an id is the same or another: no difference to measure, no tolerance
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
    const std::vector<api::DeviceInfo> devices = api::devices(validate);
    for (unsigned i = 0; i < devices.size(); ++i) {
        const api::DeviceInfo &d = devices[i];
        const bool unusable = !d.unusable.empty();
        std::printf("%c %u: %s (%s, Vulkan %u.%u.%u)%s%s%s\n", d.is_default ? '*' : ' ', i, d.name.c_str(),
                    d.type.c_str(), d.api_major, d.api_minor, d.api_patch, unusable ? " [unusable: " : "",
                    d.unusable.c_str(), unusable ? "]" : "");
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
    app.set_version_flag("--version", std::string("cylcast ") + api::version());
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
    return check.result != kExitOk ? check.result : diff.result;
}

}  // namespace

int run_cli(int argc, char **argv) {
    install_interrupt_handler();
    try {
        return run(argc, argv);
    } catch (const api::Cancelled &e) {
        std::fprintf(stderr, "cylcast: %s\n", e.what());
        return interrupted_exit_code();
    } catch (const api::InputError &e) {
        std::fprintf(stderr, "cylcast: %s\n", e.what());
        return kExitBadInput;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "cylcast: error: %s\n", e.what());
        return kExitFailed;
    }
}

}  // namespace cylcast
