// The HDF5 cylinder table (docs/importers.md): its datasets, the handles of HDF5's C
// API that its reader (import/hdf5.h) and its writer (`cylcast convert IN OUT.h5`,
// write_hdf5_table below) hold, and the writer. Settings are not in the table: an
// imported table is rendered with import_defaults().
#pragma once

#include <hdf5.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <utility>

#include "scene/scene.h"

namespace cylcast::hdf5 {

// The datasets, each of N rows: N x 3 ends, N radii, optionally N x 3 linear colours and
// N caps flags (nonzero: capped).
inline constexpr const char *kBase = "base";
inline constexpr const char *kTop = "top";
inline constexpr const char *kRadius = "radius";
inline constexpr const char *kColor = "color";
inline constexpr const char *kCaps = "caps";

// An identifier of HDF5's, closed by `Close` when it goes, so no path leaks one.
// Negative is HDF5's failure; such a handle is never closed.
template <herr_t (*Close)(hid_t)>
class Handle {
public:
    Handle() = default;
    explicit Handle(hid_t id) : id_(id) {}
    Handle(Handle &&other) noexcept : id_(std::exchange(other.id_, -1)) {}
    Handle &operator=(Handle &&other) noexcept {
        std::swap(id_, other.id_);
        return *this;
    }
    Handle(const Handle &) = delete;
    Handle &operator=(const Handle &) = delete;
    ~Handle() {
        if (id_ >= 0) Close(id_);
    }
    hid_t get() const { return id_; }
    bool valid() const { return id_ >= 0; }

private:
    hid_t id_ = -1;
};
using File = Handle<H5Fclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Properties = Handle<H5Pclose>;

// HDF5 prints its error stack to stderr unless told not to; the setting is the
// calling thread's in a thread-safe build, so each reader and writer says it first.
inline void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// The cylinders as the table, float32, in place of `path` as images are written
// (util/output_file.h): no partial file, whatever fails.
void write_table(const std::filesystem::path &path, const LargeVector<CylinderDesc> &cylinders,
                 const std::atomic<bool> *cancel);

}  // namespace cylcast::hdf5
