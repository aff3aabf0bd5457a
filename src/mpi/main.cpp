// cylcast-mpi: `cylcast render` over the ranks of an MPI job (docs/distributed.md).
// A thin client of the public API with the command line's own render flags
// (cli/render_options.h): the frames split deals a turntable's frames to the ranks,
// the rows split deals bands of rows that rank 0 encodes in order, and the scene split
// hands the library an Exchange. scripts/check-layers.py keeps it so.
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli/commands.h"
#include "cli/progress.h"
#include "cli/render_options.h"
#include "cylcast/cylcast.h"
#include "mpi/dealer.h"
#include "mpi/exchange.h"
#include "mpi/world.h"

namespace cylcast::mpi {
namespace {

// A step's failure as its rank prints it, and the exit code it gives.
struct Outcome {
    int code = kExitOk;
    std::string message;
    bool interrupted = false;
};

template <class Step>
Outcome attempt(const World &world, Step &&step) {
    // One rank speaks as `cylcast render` does, in cylcast-mpi's name.
    const std::string rank = "cylcast-mpi: " + (world.size > 1 ? "rank " + std::to_string(world.rank) + ": " : "");
    try {
        step();
        return {};
    } catch (const api::Cancelled &e) {
        return {interrupted_exit_code(), rank + e.what(), true};
    } catch (const api::InputError &e) {
        return {kExitBadInput, rank + e.what()};
    } catch (const std::exception &e) {
        return {kExitFailed, rank + "error: " + e.what()};
    }
}

// A failure before the render, agreed: every rank learns whether any failed, the
// first that did alone prints its line, and all end with its exit code. (MPI_Abort
// would bury the line under Open MPI's banner, and a rank's bad input is most often
// every rank's.)
int agree(const World &world, const Outcome &outcome) {
    int first = outcome.code != kExitOk ? int(world.rank) : int(world.size);
    check(MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
    if (first == int(world.size)) return kExitOk;
    int code = outcome.code;
    check(MPI_Bcast(&code, 1, MPI_INT, first, MPI_COMM_WORLD), "MPI_Bcast");
    if (first == int(world.rank)) std::fprintf(stderr, "%s\n", outcome.message.c_str());
    return code;
}

// The command line parsed as CLI11 tells it, its words (help, or what is wrong)
// held for the rank that prints them.
Outcome parse(const World &world, CLI::App &app, int argc, char **argv, bool &done) {
    std::ostringstream out, err;
    try {
        app.parse(argc, argv);
        return {};
    } catch (const CLI::Success &e) {
        done = true;
        app.exit(e, out, err);
        if (world.rank == 0) std::fputs(out.str().c_str(), stdout);  // the same on every rank
        return {};
    } catch (const CLI::ParseError &e) {
        app.exit(e, out, err);
        std::string text = err.str();
        if (!text.empty() && text.back() == '\n') text.pop_back();
        return {kExitBadInput, text};
    }
}

enum class Split { frames, rows, scene };

class Job {
public:
    explicit Job(const World &world) : world_(world), exchange_(world) {}

    CLI::App *add_to(CLI::App &app) {
        CLI::App *cmd = command_.add_to(app);
        cmd->add_option("--split", split_name_,
                        "How the ranks share the work: frames (the default with --frames) deals whole frames, rows "
                        "(the default for one image) bands of rows, scene (each rank a share of the cylinders)")
            ->check(CLI::IsMember({"frames", "rows", "scene"}));
        return cmd;
    }

    // Everything before the render, where a rank's failure is agreed on.
    void prepare() {
        RenderFlags &flags = command_.flags;
        split_ = split_name_ == "scene" ? Split::scene
                 : split_name_ == "rows" || (split_name_.empty() && !command_.frames) ? Split::rows
                                                                                      : Split::frames;
        const bool lead = world_.rank == 0;
        bar_ = std::make_unique<BarHook>(lead && !flags.quiet);
        api::RenderOptions options = flags.options(command_.backend(), *bar_);
        if (!lead) options.warning = [](const api::Warning &) {};  // rank 0 tells them, once
        if (split_ == Split::scene) options.exchange = &exchange_;
        session_ = std::make_unique<api::Session>(options);
        request_ = command_.request(*session_, lead || split_ == Split::frames);
        if (split_ == Split::scene) flags.input.share = {world_.rank, world_.size};
        scene_ = flags.read(load_ms_);
        if (split_ == Split::rows && flags.band_rows == 0 && world_.size > 1) {
            options.band_rows = band_rows_for(scene_->width(), scene_->height());
            session_ = std::make_unique<api::Session>(options);  // its bands are the plan's
        }
    }

    api::RenderReport render() {
        if (world_.size == 1 && split_ != Split::scene) return session_->render_to_files(take_scene(), request_, output());
        if (split_ == Split::frames) return render_frames();
        if (split_ == Split::rows) return world_.rank == 0 ? encode_rows() : render_rows();
        // The share as read is freed before the render, and the share dealt out as soon
        // as it is converted.
        api::Scene mine = api::split_scene(take_scene(), exchange_);
        return session_->render_to_files(std::move(mine), request_, output());
    }

    // Ends the job mid-render: a failure, told once (by rank 0, of the first failure
    // it hears of) and ending every rank; an interrupt (mpirun passes it to every
    // rank, and ends them so when one dies) quietly.
    [[noreturn]] void end(const Outcome &outcome) {
        api::discard_pending_outputs();
        if (dealer_ && split_ == Split::frames) discard_unfinished_frames();
        if (outcome.interrupted) {
            if (world_.size == 1) std::fprintf(stderr, "%s\n", outcome.message.c_str());  // as `cylcast render`
            std::_Exit(outcome.code);
        }
        if (dealer_) dealer_->fail(outcome.code, outcome.message);
        if (world_.rank != 0 && split_ != Split::scene) report_failure(outcome.code, outcome.message);
        std::fprintf(stderr, "%s\n", outcome.message.c_str());
        std::fflush(stderr);
        if (world_.size == 1) {  // as `cylcast render` ends
            MPI_Finalize();
            std::exit(outcome.code);
        }
        MPI_Abort(MPI_COMM_WORLD, outcome.code);
        std::abort();  // MPI_Abort does not return
    }

    // The session's last word (the validation layer's verdict), agreed on.
    void close() {
        bar_->finish();
        session_->close();
    }

    // What rank 0 prints when the job is done, and with --stats what each rank did.
    void report(api::RenderReport report) {
        unsigned long long frames = report.frames_written;
        check(MPI_Allreduce(MPI_IN_PLACE, &frames, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD),
              "MPI_Allreduce");
        const bool lead = world_.rank == 0;
        if (lead && split_ == Split::frames) report.frames_written = unsigned(frames);
        if (lead) command_.print_done(report);
        if (!command_.flags.stats) return;
        const std::string rank = world_.size > 1 ? "rank " + std::to_string(world_.rank) + ": " : "";
        if (lead && !report.backend_choice.empty()) std::fprintf(stderr, "stats: %s\n", report.backend_choice.c_str());
        print_stats(rank, load_ms_, report, report.write_ms);
        if (world_.size == 1) return;  // as `cylcast render --stats`
        const auto [first, last] = frame_span();
        std::fprintf(stderr, "%ssent %llu bytes, %.0f bytes a frame\n", rank.c_str(), (unsigned long long)bytes_sent(),
                     double(bytes_sent()) / double(last - first + 1));
    }

private:
    const std::string &output() const { return command_.output; }

    api::Scene take_scene() {
        api::Scene scene = std::move(*scene_);
        scene_.reset();
        return scene;
    }

    // The turntable's frames rendered, first to last (one image: frame 0).
    std::array<unsigned, 2> frame_span() const {
        if (request_.frame_range) return *request_.frame_range;
        return {0, std::max(1u, request_.frames) - 1};
    }

    // A rank killed while it wrote a frame leaves the library's temporary file beside
    // it (".NAME.XXXXXX"): rank 0 removes those of the frames it dealt that were not
    // finished, so that only whole frames are left.
    void discard_unfinished_frames() {
        for (const std::uint64_t item : dealer_->unfinished()) {
            const std::filesystem::path frame =
                request_.frames > 0 ? api::frame_path(output(), frame_span()[0] + unsigned(item)) : output();
            const std::string prefix = "." + frame.filename().string() + ".";
            const std::filesystem::path folder = frame.has_parent_path() ? frame.parent_path() : ".";
            std::error_code ec;
            for (const auto &entry : std::filesystem::directory_iterator(folder, ec)) {
                const std::string name = entry.path().filename().string();
                if (name.size() == prefix.size() + 6 && name.starts_with(prefix)) std::filesystem::remove(entry, ec);
            }
        }
    }

    // Every rank renders and writes the frames dealt to it, rank 0 among them.
    api::RenderReport render_frames() {
        const unsigned first = frame_span()[0];
        std::function<std::optional<std::uint64_t>()> next = ask_for_item;
        if (world_.rank == 0) {
            dealer_.emplace(world_, frame_span()[1] - first + 1, 0);
            next = [this] { return dealer_->take(); };
        }
        request_.next_frame = [first, next]() -> std::optional<unsigned> {
            const std::optional<std::uint64_t> item = next();
            return item ? std::optional<unsigned>(first + unsigned(*item)) : std::nullopt;
        };
        const api::RenderReport report = session_->render_to_files(take_scene(), request_, output());
        if (dealer_) dealer_->finish();
        return report;
    }

    // Without --band-rows, bands of at most the library's own size and at least 4 a
    // rank and frame: rank 0 renders every P-th band in step with the others, so the
    // finer the bands, the less a slow band holds them up.
    unsigned band_rows_for(unsigned width, unsigned height) const {
        const unsigned own = api::band_plan(width, height, 0).front().rows;
        return std::min(own, std::max(1u, (height + 4 * world_.size - 1) / (4 * world_.size)));
    }

    // The bands of every frame in order, numbered from 0.
    std::vector<api::BandSpec> band_plan() const {
        const unsigned rows = command_.flags.band_rows;
        return api::band_plan(scene_->width(), scene_->height(),
                              rows != 0 || world_.size == 1 ? rows : band_rows_for(scene_->width(), scene_->height()));
    }

    // Rank 0 encodes every band in order, rendering those no other rank took.
    api::RenderReport encode_rows() {
        const std::vector<api::BandSpec> plan = band_plan();
        const auto [first, last] = frame_span();
        dealer_.emplace(world_, std::uint64_t(last - first + 1) * plan.size(), world_.size - 1);
        request_.band_source = [this, &plan, first = first](const api::BandSpec &spec) -> std::optional<api::Band> {
            const std::uint64_t i = std::uint64_t(spec.frame - first) * plan.size() + spec.first_row / plan[0].rows;
            std::optional<std::vector<std::byte>> records = dealer_->band(i, interrupt_requested());
            if (!records) return std::nullopt;
            return api::Band{spec, std::move(*records)};
        };
        const api::RenderReport report = session_->render_to_files(take_scene(), request_, output());
        dealer_->finish();
        return report;
    }

    // The other ranks render the bands dealt to them and send them to rank 0.
    api::RenderReport render_rows() {
        const std::vector<api::BandSpec> plan = band_plan();
        const unsigned first = frame_span()[0];
        return session_->render_bands(
            *scene_, request_,
            [&]() -> std::optional<api::BandSpec> {
                const std::optional<std::uint64_t> item = ask_for_item();
                if (!item) return std::nullopt;
                api::BandSpec spec = plan[*item % plan.size()];
                spec.frame = first + unsigned(*item / plan.size());
                return spec;
            },
            [](api::Band &&band) { send_band(band.records); });
    }

    World world_;
    MpiExchange exchange_;
    RenderCommand command_;
    std::string split_name_;
    Split split_ = Split::frames;
    std::unique_ptr<BarHook> bar_;
    std::unique_ptr<api::Session> session_;
    api::RenderRequest request_;
    std::optional<api::Scene> scene_;
    double load_ms_ = 0;
    std::optional<Dealer> dealer_;
};

int run(int argc, char **argv) {
    const World world = mpi::world();
    Job job(world);
    CLI::App app{"cylcast-mpi: cylcast render over the ranks of an MPI job, bit for bit the image of one process"};
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("cylcast-mpi ") + api::version());
    job.add_to(app);
    bool done = false;
    int code = agree(world, parse(world, app, argc, argv, done));
    if (code != kExitOk || done) return code;
    code = agree(world, attempt(world, [&] { job.prepare(); }));
    if (code != kExitOk) return code;
    api::RenderReport report;
    const Outcome rendered = attempt(world, [&] { report = job.render(); });
    if (rendered.code != kExitOk) job.end(rendered);
    code = agree(world, attempt(world, [&] { job.close(); }));
    if (code == kExitOk) job.report(report);
    return code;
}

}  // namespace
}  // namespace cylcast::mpi

int main(int argc, char **argv) {
    // Rank 0's dealing thread makes every MPI call while its rendering thread renders;
    // the rendering thread makes them before and after: one thread at a time.
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
        std::fprintf(stderr, "cylcast-mpi: this MPI library does not allow MPI_THREAD_SERIALIZED\n");
        MPI_Abort(MPI_COMM_WORLD, cylcast::kExitFailed);
    }
    cylcast::install_interrupt_handler();
    const int code = cylcast::mpi::run(argc, argv);
    MPI_Finalize();
    return code;
}
