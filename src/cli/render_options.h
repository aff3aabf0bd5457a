// What the front ends that render share: the flags of `cylcast render` (check and
// convert take some of them), the request and options they make, the progress bar's
// hook and the lines printed after a render. Compiled into each executable that
// renders from a command line (cylcast, and cylcast-mpi of src/mpi/), which, like
// this, use the public API alone.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/progress.h"
#include "cylcast/cylcast.h"

namespace cylcast {

namespace api = cylcast::api;

// Ctrl-C during the load, which does not poll, takes effect after it.
void stop_if_interrupted();
// Numbers as a flag's message shows them: "1.5,nan,2".
std::string format_numbers(const std::vector<double> &values);
std::string count_of(std::uint64_t n, const std::string &one);
// This process's peak resident memory so far, in MiB.
double peak_memory_mb();
// The stats line of --stats: the split of the time, the peak, and its estimate, in
// MiB, after `prefix` ("rank 1: " where several processes print).
void print_stats(const std::string &prefix, double load_ms, const api::RenderReport &report, double write_ms);

// The progress bar, made on the first report, when the total is known.
class BarHook {
public:
    explicit BarHook(bool wanted) : wanted_(wanted) {}
    void operator()(const api::Progress &p);
    void finish() { bar_.reset(); }

private:
    bool wanted_;
    std::unique_ptr<ProgressBar> bar_;
    unsigned frame_ = 0;
    bool labelled_ = false;
};

// Options shared by the commands that render.
struct RenderFlags {
    std::string scene;
    api::LoadOptions input;
    std::vector<double> view;  // --view azimuth,elevation
    bool orthographic = false;
    double margin = 0.05;      // --margin, as api::View's
    unsigned threads = 0;
    std::optional<unsigned> device;
    bool validate = false;
    double timeout = 120;
    unsigned band_rows = 0;
    bool quiet = false;
    bool stats = false;

    void add_to(CLI::App &cmd);
    // What the input is read with and seen from; also all that convert takes.
    void add_input_to(CLI::App &cmd);
    api::View view_of() const;
    api::RenderOptions options(api::Backend backend, BarHook &bar) const;
    // The scene as the flags read it (load_ms), the interrupt looked at after it.
    api::Scene read(double &load_ms);
};

// `render`'s flags.
struct RenderCommand {
    RenderFlags flags;
    std::string output;
    std::string aov_name = "color";
    bool preview = false;
    std::string backend_name = "auto";
    std::optional<unsigned> frames;
    std::optional<std::string> frame_range;  // FIRST:LAST
    double orbit_degrees = 360;
    std::optional<double> outline_width;
    std::vector<double> outline_color;  // R,G,B

    // The subcommand "render" of `app`, its flags bound here.
    CLI::App *add_to(CLI::App &app);
    api::Backend backend() const;
    // The request the flags make, its files checked by `session` (before the load)
    // where this process `writes` them, and then its outline.
    api::RenderRequest request(api::Session &session, bool writes = true) const;
    // "turn_%02d.png: 5 frames ..." as `render` prints it on success.
    void print_done(const api::RenderReport &report) const;

private:
    std::optional<api::Outline> outline(api::Aov aov) const;
    std::optional<std::array<unsigned, 2>> frames_picked() const;
};

}  // namespace cylcast
