// How the frames and rows splits share out their work: items (frames, or bands of
// frames, in order) numbered from 0, dealt to ranks as they ask. Rank 0 holds the
// deck: a thread of its own answers the other ranks (it alone calls MPI while its
// rank renders) and takes their bands in, while rank 0's rendering thread takes the
// next undealt item itself from the same counter.
#pragma once

#include <atomic>
#include <cstddef>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "mpi/world.h"

namespace cylcast::mpi {

class Dealer {
public:
    // `window`: for bands, how many may be dealt beyond the last one rank 0 took
    // itself, so that rank 0 renders its share too (it takes the band it encodes next
    // where nobody has, while the others render the next ones) and holds at most that
    // many; 0 for frames, which their ranks write themselves.
    Dealer(const World &world, std::uint64_t items, std::uint64_t window);
    ~Dealer();
    Dealer(const Dealer &) = delete;
    Dealer &operator=(const Dealer &) = delete;

    // Frames: the next undealt item, for rank 0 itself.
    std::optional<std::uint64_t> take();
    // Bands, asked for in order: item i's records as the rank that rendered it sent
    // them, or nothing where rank 0 took it itself (or `cancel` is set: rank 0's
    // renderer then stops).
    std::optional<std::vector<std::byte>> band(std::uint64_t i, const std::atomic<bool> &cancel);
    // Waits until every other rank has been told there is nothing left.
    void finish();
    // The items dealt to other ranks that they have not finished (asked again since).
    std::vector<std::uint64_t> unfinished();
    // Ends the whole job with `code` and rank 0's `message`, unless another rank's
    // failure came first: the first alone is printed, by the thread that calls MPI.
    [[noreturn]] void fail(int code, const std::string &message);

private:
    enum class Answer { wait, dealt, nothing_left };
    std::optional<std::uint64_t> take_within(std::uint64_t limit);
    Answer answer(int worker);
    void serve();

    World world_;
    std::uint64_t items_;
    std::uint64_t window_;
    std::atomic<std::uint64_t> next_{0};      // the next undealt item
    std::atomic<std::uint64_t> own_{0};       // bands: 1 + the last item rank 0 took itself
    std::atomic<int> failure_code_{0};
    std::string failure_;  // rank 0's line, set before failure_code_
    std::mutex lock_;
    std::condition_variable arrived_;
    std::map<std::uint64_t, std::vector<std::byte>> bands_;  // received, not yet encoded
    std::vector<std::optional<std::uint64_t>> dealt_;        // by rank: the item it works on
    std::deque<int> waiting_;                                // ranks that asked, not yet answered
    std::thread thread_;
};

// A rank other than 0: the next item rank 0 deals it, or nothing when none is left.
std::optional<std::uint64_t> ask_for_item();
// A rank other than 0: the records of the band it was dealt last.
void send_band(const std::vector<std::byte> &records);
// A rank other than 0 that failed: rank 0 prints `message`, unless another failure
// came first, and ends the job with `code`.
[[noreturn]] void report_failure(int code, const std::string &message);

}  // namespace cylcast::mpi
