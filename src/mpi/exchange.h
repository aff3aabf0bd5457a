// The scene split's transport (cylcast/distributed.h): the library's collective calls
// over MPI_COMM_WORLD, made on the thread that renders.
#pragma once

#include "cylcast/cylcast.h"
#include "mpi/world.h"

namespace cylcast::mpi {

class MpiExchange : public api::Exchange {
public:
    explicit MpiExchange(const World &world) : world_(world) {}
    unsigned rank() const override { return world_.rank; }
    unsigned size() const override { return world_.size; }
    void all_min(std::span<std::uint64_t> values) override;
    void all_or(std::span<std::uint32_t> values) override;
    std::vector<std::byte> all_to_all(const std::vector<std::vector<std::byte>> &to) override;
    std::uint64_t bytes_sent() const override { return mpi::bytes_sent(); }

private:
    World world_;
};

}  // namespace cylcast::mpi
