#include "cli/progress.h"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>

#include "cylcast/tools.h"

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
        api::discard_pending_outputs();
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

ProgressBar::ProgressBar(bool wanted) : wanted_(wanted), shown_(wanted && isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() {
    if (drawn_) std::fprintf(stderr, "\r%70s\r", "");
}

// Rounded before it is split, or 59.6 s would read "60 s" and 119.6 s "1 min 60 s";
// the hour form rounds to the minute the same way. In doubles, so that no estimate,
// however large, overflows an integer.
std::string duration_text(double seconds) {
    char text[48];
    const double whole = std::round(seconds);
    const double minutes = std::round(seconds / 60);
    if (whole < 60) std::snprintf(text, sizeof text, "%.0f s", whole);
    else if (whole < 3600) std::snprintf(text, sizeof text, "%.0f min %02.0f s", std::floor(whole / 60), std::fmod(whole, 60));
    else std::snprintf(text, sizeof text, "%.0f h %02.0f min", std::floor(minutes / 60), std::fmod(minutes, 60));
    return text;
}

double ProgressBar::elapsed_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::set_label(std::string label) {
    label_ = std::move(label);
}

// Seconds left at the rate so far; negative while too little is done to tell.
double ProgressBar::seconds_left(double now_ms) const {
    if (now_ms < 500) return -1;
    return api::seconds_left(progress_, now_ms / 1000);
}

void ProgressBar::update(const api::Progress &progress) {
    progress_ = progress;
    double now = elapsed_ms();
    announce_if_long(now);
    if (!shown_ || now - last_draw_ms_ < 100) return;
    last_draw_ms_ = now;
    draw();
}

// One line, on a terminal or not, for a render that will take more than a minute:
// told once, from the rate of its first seconds.
void ProgressBar::announce_if_long(double now_ms) {
    if (announced_ || !wanted_ || now_ms < 1000) return;
    announced_ = true;
    const double left = seconds_left(now_ms);
    if (left + now_ms / 1000 <= 60) return;
    if (drawn_) std::fprintf(stderr, "\r%70s\r", "");
    std::fprintf(stderr, "cylcast: this render will take about %s more (from the rate of its first %.1f s)\n",
                 duration_text(left).c_str(), now_ms / 1000);
}

void ProgressBar::draw() {
    constexpr int kWidth = 30;
    const double fraction = std::clamp(progress_.work, 0.0, 1.0);
    int filled = int(fraction * kWidth);
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
    bar[kWidth] = '\0';
    const double now = elapsed_ms(), left = seconds_left(now);
    const std::string eta = left < 0 ? "" : ", " + duration_text(left) + " left";
    std::fprintf(stderr, "\r%s [%s] %3d%%  %.1f s%s ", label_.c_str(), bar, int(fraction * 100), now / 1000,
                 eta.c_str());
    std::fflush(stderr);
    drawn_ = true;
}

}  // namespace cylcast
