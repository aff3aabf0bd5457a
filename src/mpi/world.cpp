#include "mpi/world.h"

#include <algorithm>
#include <chrono>
#include <thread>
#include <string>

#include "cylcast/error.h"

namespace cylcast::mpi {
namespace {

constexpr std::size_t kPieceBytes = std::size_t(1) << 30;
constexpr auto kPoll = std::chrono::microseconds(200);

}  // namespace

World world() {
    int rank = 0, size = 1;
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
    return {unsigned(rank), unsigned(size)};
}

void check(int code, const char *call) {
    if (code == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(code, text, &length);
    throw api::RenderError(std::string(call) + ": " + std::string(text, std::size_t(length)));
}

std::uint64_t &bytes_sent() {
    static std::uint64_t sent = 0;
    return sent;
}

void send_bytes(std::span<const std::byte> bytes, int to, int tag) {
    send_number(std::int64_t(bytes.size()), to, tag);
    for (std::size_t at = 0; at < bytes.size(); at += kPieceBytes) {
        const std::size_t piece = std::min(kPieceBytes, bytes.size() - at);
        check(MPI_Send(bytes.data() + at, int(piece), MPI_BYTE, to, tag, MPI_COMM_WORLD), "MPI_Send");
        bytes_sent() += piece;
    }
}

std::vector<std::byte> receive_bytes(int from, int tag) {
    std::vector<std::byte> bytes(std::size_t(receive_number(from, tag)));
    for (std::size_t at = 0; at < bytes.size(); at += kPieceBytes) {
        const std::size_t piece = std::min(kPieceBytes, bytes.size() - at);
        check(MPI_Recv(bytes.data() + at, int(piece), MPI_BYTE, from, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
              "MPI_Recv");
    }
    return bytes;
}

void send_number(std::int64_t number, int to, int tag) {
    check(MPI_Send(&number, 1, MPI_INT64_T, to, tag, MPI_COMM_WORLD), "MPI_Send");
    bytes_sent() += sizeof number;
}

// Polled, with a sleep between looks: Open MPI's blocking receive spins, and a rank
// waiting for its next deal would take a core from the ranks that render beside it.
std::int64_t receive_number(int from, int tag) {
    std::int64_t number = 0;
    MPI_Request request = MPI_REQUEST_NULL;
    check(MPI_Irecv(&number, 1, MPI_INT64_T, from, tag, MPI_COMM_WORLD, &request), "MPI_Irecv");
    for (int done = 0;;) {
        check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
        if (done) return number;
        std::this_thread::sleep_for(kPoll);
    }
}

}  // namespace cylcast::mpi
