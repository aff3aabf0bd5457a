#include "mpi/dealer.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace cylcast::mpi {
namespace {

enum Tag : int { kAsk = 1, kDeal = 2, kBand = 3, kFailed = 4 };
constexpr std::int64_t kNothingLeft = -1;
// How long the dealing thread sleeps when nothing came: Open MPI's blocking calls
// spin, which would take a core from the ranks that render on this machine.
constexpr auto kPoll = std::chrono::microseconds(300);
// How long a rank that reported its failure waits for rank 0 to end the job.
constexpr auto kFailureHeard = std::chrono::seconds(30);

[[noreturn]] void end_job(int code, const std::string &message) {
    std::fprintf(stderr, "%s\n", message.c_str());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::abort();  // MPI_Abort does not return
}

}  // namespace

Dealer::Dealer(const World &world, std::uint64_t items, std::uint64_t window)
    : world_(world), items_(items), window_(window), dealt_(world.size) {
    if (world.size > 1) thread_ = std::thread([this] { serve(); });
}

Dealer::~Dealer() {
    if (thread_.joinable()) thread_.join();
}

std::optional<std::uint64_t> Dealer::take_within(std::uint64_t limit) {
    std::uint64_t i = next_.load();
    while (i < std::min(items_, limit))
        if (next_.compare_exchange_weak(i, i + 1)) return i;
    return std::nullopt;
}

std::optional<std::uint64_t> Dealer::take() {
    return take_within(items_);
}

std::optional<std::vector<std::byte>> Dealer::band(std::uint64_t i, const std::atomic<bool> &cancel) {
    std::uint64_t expected = i;
    if (next_.compare_exchange_strong(expected, i + 1)) {  // nobody took it: rank 0 renders it
        own_.store(i + 1);
        return std::nullopt;
    }
    std::unique_lock<std::mutex> hold(lock_);
    while (!bands_.contains(i)) {
        if (cancel.load()) return std::nullopt;
        arrived_.wait_for(hold, std::chrono::milliseconds(50));
    }
    std::vector<std::byte> records = std::move(bands_.at(i));
    bands_.erase(i);
    return records;
}

void Dealer::finish() {
    if (thread_.joinable()) thread_.join();
}

std::vector<std::uint64_t> Dealer::unfinished() {
    const std::lock_guard<std::mutex> hold(lock_);
    std::vector<std::uint64_t> items;
    for (const std::optional<std::uint64_t> &item : dealt_)
        if (item) items.push_back(*item);
    return items;
}

void Dealer::fail(int code, const std::string &message) {
    failure_ = message;
    failure_code_.store(code);
    finish();  // the dealing thread ends the job, unless it has already ended
    end_job(code, message);
}

// Deals `worker` its next item, or tells it none is left; or neither, where it must
// wait for rank 0 to encode more bands first.
Dealer::Answer Dealer::answer(int worker) {
    const std::optional<std::uint64_t> item = take_within(window_ == 0 ? items_ : own_.load() + window_);
    if (!item && next_.load() < items_) return Answer::wait;
    {
        const std::lock_guard<std::mutex> hold(lock_);
        dealt_[std::size_t(worker)] = item;
    }
    send_number(item ? std::int64_t(*item) : kNothingLeft, worker, kDeal);
    return item ? Answer::dealt : Answer::nothing_left;
}

void Dealer::serve() {
    unsigned working = world_.size - 1;  // ranks not yet told that nothing is left
    while (working > 0) {
        if (const int code = failure_code_.load()) end_job(code, failure_);
        for (auto w = waiting_.begin(); w != waiting_.end();) {
            const Answer answered = answer(*w);
            if (answered == Answer::nothing_left) --working;
            w = answered == Answer::wait ? w + 1 : waiting_.erase(w);
        }
        if (working == 0) break;
        int arrived = 0;
        MPI_Status status{};
        check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &arrived, &status), "MPI_Iprobe");
        if (!arrived) {
            std::this_thread::sleep_for(kPoll);
            continue;
        }
        const int from = status.MPI_SOURCE;
        if (status.MPI_TAG == kFailed) {
            const int code = int(receive_number(from, kFailed));
            const std::vector<std::byte> text = receive_bytes(from, kFailed);
            end_job(code, std::string(reinterpret_cast<const char *>(text.data()), text.size()));
        }
        if (status.MPI_TAG == kAsk) {
            receive_number(from, kAsk);
            const std::lock_guard<std::mutex> hold(lock_);
            dealt_[std::size_t(from)].reset();  // it has finished what it had
            waiting_.push_back(from);
            continue;
        }
        std::vector<std::byte> records = receive_bytes(from, kBand);
        const std::lock_guard<std::mutex> hold(lock_);
        bands_.emplace(*dealt_[std::size_t(from)], std::move(records));
        arrived_.notify_one();
    }
}

std::optional<std::uint64_t> ask_for_item() {
    send_number(0, 0, kAsk);
    const std::int64_t item = receive_number(0, kDeal);
    if (item == kNothingLeft) return std::nullopt;
    return std::uint64_t(item);
}

void send_band(const std::vector<std::byte> &records) {
    send_bytes(records, 0, kBand);
}

void report_failure(int code, const std::string &message) {
    send_number(code, 0, kFailed);
    send_bytes(std::as_bytes(std::span(message.data(), message.size())), 0, kFailed);
    std::this_thread::sleep_for(kFailureHeard);  // rank 0 ends the job meanwhile
    end_job(code, message);
}

}  // namespace cylcast::mpi
