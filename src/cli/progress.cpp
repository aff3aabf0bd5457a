#include "cli/progress.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>

#include "image/output_file.h"

namespace cylcast {
namespace {

std::atomic<bool> interrupted{false};
volatile std::sig_atomic_t interrupting_signal = 0;
std::atomic<std::int64_t> first_signal_ns{0};

std::int64_t monotonic_ns() {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
    return std::int64_t(now.tv_sec) * 1000000000 + now.tv_nsec;
}

// A second signal ends the process at once, but only a second later: one Ctrl-C can
// arrive twice (`timeout` signals both the process and its group). It takes the
// temporary output file with it, if one is being written.
extern "C" void on_interrupt(int signal) {
    std::int64_t now = monotonic_ns();
    std::int64_t first = first_signal_ns.load();
    if (first != 0 && now - first > 1000000000) {
        discard_pending_temporary();
        _exit(128 + signal);
    }
    if (first == 0) first_signal_ns.store(now);
    interrupting_signal = signal;
    interrupted.store(true);
}

}  // namespace

void install_interrupt_handler() {
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
}

const std::atomic<bool> &interrupt_requested() {
    return interrupted;
}

int interrupted_exit_code() {
    return 128 + (interrupting_signal != 0 ? int(interrupting_signal) : SIGINT);
}

ProgressBar::ProgressBar(std::uint64_t total, bool wanted) : total_(total), shown_(wanted && isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() {
    if (drawn_) std::fprintf(stderr, "\r%60s\r", "");
}

void ProgressBar::set_label(std::string label) {
    label_ = std::move(label);
}

void ProgressBar::add(std::uint64_t done) {
    done_ = std::min(total_, done_ + done);
    double now = since_start_.milliseconds();
    if (!shown_ || now - last_draw_ms_ < 100) return;
    last_draw_ms_ = now;
    draw();
}

void ProgressBar::draw() {
    constexpr int kWidth = 30;
    double fraction = total_ == 0 ? 1.0 : double(done_) / double(total_);
    int filled = int(fraction * kWidth);
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    std::fprintf(stderr, "\r%s [%s] %3d%%  %.1f s", label_.c_str(), bar, int(fraction * 100),
                 since_start_.milliseconds() / 1000);
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace cylcast
