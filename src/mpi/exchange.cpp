#include "mpi/exchange.h"

#include <algorithm>
#include <climits>

namespace cylcast::mpi {
namespace {

// MPI counts are ints: long spans go in pieces.
constexpr std::size_t kPiece = std::size_t(1) << 28;

// Counted as what this rank hands in: the reduction's own traffic is MPI's choice.
template <class T>
void all_reduce(std::span<T> values, MPI_Datatype type, MPI_Op op, unsigned ranks) {
    for (std::size_t at = 0; at < values.size(); at += kPiece) {
        const std::size_t piece = std::min(kPiece, values.size() - at);
        check(MPI_Allreduce(MPI_IN_PLACE, values.data() + at, int(piece), type, op, MPI_COMM_WORLD), "MPI_Allreduce");
        if (ranks > 1) bytes_sent() += piece * sizeof(T);
    }
}

}  // namespace

void MpiExchange::all_min(std::span<std::uint64_t> values) {
    all_reduce(values, MPI_UINT64_T, MPI_MIN, world_.size);
}

void MpiExchange::all_or(std::span<std::uint32_t> values) {
    all_reduce(values, MPI_UINT32_T, MPI_BOR, world_.size);
}

// What a rank sends each other rank in one round of all_to_all: the round's send
// buffer (at most this times the ranks) is all the memory it adds to the parts.
constexpr std::size_t kRoundPiece = std::size_t(1) << 20;

// In rounds, each rank sending at most kRoundPiece bytes to each other rank a round,
// so that every count and displacement fits an int and the send buffer stays small;
// the parts arrive straight in the result where its offsets fit an int.
std::vector<std::byte> MpiExchange::all_to_all(const std::vector<std::vector<std::byte>> &to) {
    const std::size_t ranks = world_.size;
    if (to.size() != ranks) throw api::RenderError("all_to_all: " + std::to_string(to.size()) + " parts for " +
                                                   std::to_string(ranks) + " ranks");
    std::vector<std::uint64_t> sizes(ranks), from(ranks);
    for (std::size_t r = 0; r < ranks; ++r) sizes[r] = to[r].size();
    check(MPI_Alltoall(sizes.data(), 1, MPI_UINT64_T, from.data(), 1, MPI_UINT64_T, MPI_COMM_WORLD), "MPI_Alltoall");
    mpi::bytes_sent() += (ranks - 1) * sizeof(std::uint64_t);
    std::vector<std::size_t> offset(ranks + 1, 0);  // where each rank's part lands in the result
    for (std::size_t r = 0; r < ranks; ++r) offset[r + 1] = offset[r] + from[r];
    std::vector<std::byte> result(offset[ranks]);
    const std::size_t piece_cap = std::min<std::size_t>(kRoundPiece, std::size_t(INT_MAX) / ranks);
    const bool in_place = result.size() <= std::size_t(INT_MAX);
    const std::uint64_t longest = std::max(*std::max_element(sizes.begin(), sizes.end()),
                                           *std::max_element(from.begin(), from.end()));
    std::uint64_t rounds = (longest + piece_cap - 1) / piece_cap;
    check(MPI_Allreduce(MPI_IN_PLACE, &rounds, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce");
    std::vector<std::byte> out, in;
    std::vector<int> send_counts(ranks), send_at(ranks), receive_counts(ranks), receive_at(ranks);
    for (std::uint64_t round = 0; round < rounds; ++round) {
        const std::size_t start = round * piece_cap;
        out.clear();
        for (std::size_t r = 0; r < ranks; ++r) {
            const std::size_t n = to[r].size() > start ? std::min(piece_cap, to[r].size() - start) : 0;
            send_at[r] = int(out.size());
            send_counts[r] = int(n);
            out.insert(out.end(), to[r].begin() + std::ptrdiff_t(std::min(start, to[r].size())),
                       to[r].begin() + std::ptrdiff_t(std::min(start, to[r].size()) + n));
            if (r != world_.rank) mpi::bytes_sent() += n;
        }
        int total = 0;
        for (std::size_t r = 0; r < ranks; ++r) {
            receive_at[r] = in_place ? int(offset[r] + std::min<std::uint64_t>(start, from[r])) : total;
            receive_counts[r] = int(from[r] > start ? std::min<std::uint64_t>(piece_cap, from[r] - start) : 0);
            total += receive_counts[r];
        }
        if (!in_place) in.resize(std::size_t(total));
        check(MPI_Alltoallv(out.data(), send_counts.data(), send_at.data(), MPI_BYTE,
                            in_place ? result.data() : in.data(), receive_counts.data(), receive_at.data(), MPI_BYTE,
                            MPI_COMM_WORLD),
              "MPI_Alltoallv");
        if (in_place) continue;
        for (std::size_t r = 0; r < ranks; ++r)
            std::copy_n(in.begin() + receive_at[r], receive_counts[r], result.begin() + std::ptrdiff_t(offset[r] + start));
    }
    return result;
}

}  // namespace cylcast::mpi
