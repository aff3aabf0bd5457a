// libFuzzer's entry point for the HDF5 cylinder table (import/hdf5.h): the bytes are
// written to a file and read whole, then in shares of 2 to 5 (a count taken from the
// input). An InputError naming the file is the right answer to bad bytes; any other
// exception, a crash, a sanitizer report, a leak or a timeout is a finding, and so is
// a table read whole whose shares fail or do not make the whole, each cylinder with its
// index, to the bit. Built by scripts/fuzz.sh (-DCYLCAST_FUZZ=ON); its corpus is
// tests/fuzz/hdf5_corpus (tests/fuzz/make_hdf5_corpus.py).
//
// libhdf5 itself is not instrumented: the sanitizers see its heap through malloc and
// memcpy, and a wild read or write of its own only when it faults. It leaks a little
// on some corrupt files, which tests/lsan.supp names (scripts/fuzz.sh passes it on);
// so that the suppression hides none of cylcast's own leaks, every read must leave no
// identifier of HDF5's open: the handles of import/hdf5.cpp close them all.
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "import/hdf5.h"
#include "util/error.h"

namespace {

const std::filesystem::path &input_path() {
    static const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("cylcast_hdf5_fuzz_" + std::to_string(::getpid()) + ".h5");
    return path;
}

std::optional<cylcast::Scene> read(cylcast::Share share) {
    try {
        return cylcast::load_hdf5(input_path(), share);
    } catch (const cylcast::InputError &error) {
        if (!std::string(error.what()).starts_with(input_path().string() + ": ")) std::abort();
        return std::nullopt;
    }
}

std::optional<cylcast::Scene> load(cylcast::Share share) {
    std::optional<cylcast::Scene> scene = read(share);
    if (H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) != 0) std::abort();
    return scene;
}

bool same(const cylcast::CylinderDesc &a, const cylcast::CylinderDesc &b) {
    return std::memcmp(&a.base, &b.base, sizeof a.base) == 0 && std::memcmp(&a.top, &b.top, sizeof a.top) == 0 &&
           std::memcmp(&a.radius, &b.radius, sizeof a.radius) == 0 &&
           std::memcmp(&a.color, &b.color, sizeof a.color) == 0 && a.ends == b.ends;
}

// What every reader must keep (scene.h): the limits the renderers rely on.
bool within_limits(const cylcast::Scene &scene) {
    for (const cylcast::CylinderDesc &c : scene.cylinders)
        if (!(c.radius > 0) || c.base == c.top) return false;
    return scene.cylinders.size() <= cylcast::kMaxCylinders && scene.indices.empty();
}

void shares_make_the_whole(const cylcast::Scene &whole, unsigned count) {
    std::size_t next = 0;
    for (unsigned index = 0; index < count; ++index) {
        const std::optional<cylcast::Scene> share = load({index, count});
        if (!share || share->indices.size() != share->cylinders.size()) std::abort();
        for (std::size_t k = 0; k < share->cylinders.size(); ++k, ++next)
            if (next >= whole.cylinders.size() || share->indices[k] != next ||
                !same(share->cylinders[k], whole.cylinders[next]))
                std::abort();
    }
    if (next != whole.cylinders.size()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t *data, std::size_t size) {
    {
        std::ofstream out(input_path(), std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char *>(data), std::streamsize(size));
    }
    const std::optional<cylcast::Scene> whole = load({});
    if (!whole) return 0;
    if (!within_limits(*whole)) std::abort();
    shares_make_the_whole(*whole, 2 + unsigned(size % 4));
    return 0;
}
