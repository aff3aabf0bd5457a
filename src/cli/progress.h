// What a long render shows and obeys on the terminal: a progress bar on stderr, and
// Ctrl-C, which stops it cleanly (no file is written).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include <chrono>

#include "cylcast/session.h"

namespace cylcast {

// The first SIGINT or SIGTERM sets the flag that the renderers poll between pieces of
// work, and the image writer up to its rename; another one more than a second later
// ends the process at once, and removes the temporary output file being written.
void install_interrupt_handler();
const std::atomic<bool> &interrupt_requested();
// As a shell reports a process the signal ended: 130 for SIGINT, 143 for SIGTERM.
int interrupted_exit_code();

// "rendering [#######.............]  35%  2.1 s, 4 s left", redrawn at most ten times
// a second, only when stderr is a terminal and the bar is wanted; erased when done.
// The share and the time left are of the work (api::Progress::work: rows weighed by
// their cost), not of the pixels. A render that will take more than a minute by the
// rate of its first second is told so in one line, on a terminal or not, unless the
// bar is not wanted (--quiet).
// "12 s", "3 min 05 s", "2 h 10 min".
std::string duration_text(double seconds);

class ProgressBar {
public:
    explicit ProgressBar(bool wanted);
    ~ProgressBar();
    ProgressBar(const ProgressBar &) = delete;
    ProgressBar &operator=(const ProgressBar &) = delete;
    void update(const api::Progress &progress);
    void set_label(std::string label);  // "frame 3/36" in place of "rendering"

private:
    void draw();
    double seconds_left(double now_ms) const;
    void announce_if_long(double now_ms);

    api::Progress progress_;
    bool wanted_;
    bool shown_;
    bool announced_ = false;
    bool drawn_ = false;
    double elapsed_ms() const;
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    double last_draw_ms_ = -1e9;
    std::string label_ = "rendering";
};

}  // namespace cylcast
