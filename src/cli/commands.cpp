#include "cli/commands.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/progress.h"
#include "cli/render_options.h"
#include "cylcast/cylcast.h"

// The command line is a client of the public API (include/cylcast/) and of nothing
// else: it turns flags into the API's options, prints what the API reports, and maps
// its exceptions to exit codes. scripts/check-layers.py keeps it so.

namespace cylcast {
namespace {

// ---- render ---------------------------------------------------------------------

struct RenderRun {
    RenderCommand command;

    void add_to(CLI::App &app) {
        command.add_to(app)->final_callback([this] { run(); });
    }

    void run() {
        RenderFlags &flags = command.flags;
        BarHook bar(!flags.quiet);
        api::Session session(flags.options(command.backend(), bar));
        const api::RenderRequest request = command.request(session);
        double load_ms = 0;
        api::Scene scene = flags.read(load_ms);
        const api::RenderReport report = session.render_to_files(std::move(scene), request, command.output);
        bar.finish();
        session.close();
        command.print_done(report);
        if (!flags.stats) return;
        if (!report.backend_choice.empty()) std::fprintf(stderr, "stats: %s\n", report.backend_choice.c_str());
        print_stats("", load_ms, report, report.write_ms);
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
        cmd->add_option("-o,--output", output, "Scene file (.json) or cylinder table (.h5, .hdf5) to write")->required();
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
        if (flags.stats) print_stats("", load_ms, r.report, 0);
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
    RenderRun render;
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
