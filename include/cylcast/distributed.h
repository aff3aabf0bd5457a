// Rendering over several processes, bit for bit the image of one: the hooks that a
// distributed front end (cylcast-mpi, src/mpi/) drives. The library knows no MPI: a
// front end hands it an Exchange, its transport, and deals frames and bands out.
//
// Three splits (docs/distributed.md):
// - frames: each rank renders the turntable frames a dealer gives it
//   (RenderRequest::next_frame), each written whole by the rank that rendered it;
// - rows: ranks render bands of rows (Session::render_bands), which one rank encodes
//   in order as they arrive (RenderRequest::band_source);
// - scene: each rank holds a share of the cylinders (split_scene), every rank traces
//   every ray against its share, and the Exchange combines the answers exactly
//   (RenderOptions::exchange).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cylcast/export.h"

namespace cylcast::api {

class Scene;

// What a group of processes offers each other. Every call is collective: each rank
// makes the same calls in the same order, with spans of the same length. A failure
// throws (a RenderError), and the front end ends the whole group.
class CYLCAST_API Exchange {
public:
    virtual ~Exchange() = default;
    virtual unsigned rank() const = 0;
    virtual unsigned size() const = 0;
    // In place, element by element: the least of every rank's values.
    virtual void all_min(std::span<std::uint64_t> values) = 0;
    // In place, element by element: the bitwise or of every rank's values.
    virtual void all_or(std::span<std::uint32_t> values) = 0;
    // to[r] goes to rank r (to.size() == size()); returns what every rank sent this
    // one, rank 0's first, concatenated.
    virtual std::vector<std::byte> all_to_all(const std::vector<std::vector<std::byte>> &to) = 0;
    // The bytes this rank has sent so far, for the benchmark.
    virtual std::uint64_t bytes_sent() const = 0;
};

// One band of rows of one frame as pixel records: what a rank renders for the rank
// that encodes (Session::render_bands, RenderRequest::band_source). The records are
// the renderer's own and are read back only by the same build of the library.
struct BandSpec {
    unsigned frame = 0;
    unsigned first_row = 0;
    unsigned rows = 0;
};
struct Band {
    BandSpec spec;
    std::vector<std::byte> records;
};

// The bands a render cuts each frame of `width` x `height` into for `band_rows`
// (RenderOptions::band_rows, 0: as many as fit the band's budget), top to bottom: the
// same on every rank.
CYLCAST_API std::vector<BandSpec> band_plan(unsigned width, unsigned height, unsigned band_rows);

// The scene split. Every rank passes the cylinders it read (together every cylinder of
// one scene, no two ranks the same, each keeping its index in the scene file, as
// LoadOptions::share reads them) and the same settings; each gets back about 1/P of
// them, chosen by a spatial split, and the settings framed from the whole scene, so
// that a render with RenderOptions::exchange is the image one process makes.
CYLCAST_API Scene split_scene(const Scene &share, Exchange &exchange);
// The same with the share handed over: where this was its last copy, its cylinders
// are freed as soon as they are sent, which lowers the peak.
CYLCAST_API Scene split_scene(Scene &&share, Exchange &exchange);

}  // namespace cylcast::api
