// The MPI below cylcast-mpi: this process's rank, checked calls, and bytes sent in
// pieces whose counts fit MPI's int, each counted for --stats.
#pragma once

#include <mpi.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace cylcast::mpi {

struct World {
    unsigned rank = 0;
    unsigned size = 1;
};
World world();

// A RenderError naming the call and MPI's text of `code` where it is not MPI_SUCCESS
// (the default error handler ends the job first; a communicator told to return
// errors gets here).
void check(int code, const char *call);

// Every byte this process has sent so far.
std::uint64_t &bytes_sent();

// One message of bytes to `to` (a length, then pieces of at most 1 GiB), and its
// receipt from `from`: the pieces of one sender and tag arrive in order.
void send_bytes(std::span<const std::byte> bytes, int to, int tag);
std::vector<std::byte> receive_bytes(int from, int tag);

// A 64-bit number to `to` and from `from`.
void send_number(std::int64_t number, int to, int tag);
std::int64_t receive_number(int from, int tag);

}  // namespace cylcast::mpi
