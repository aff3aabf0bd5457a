// The HDF5 cylinder table: datasets base (N x 3), top (N x 3), radius (N), and
// optionally color (N x 3, linear) and caps (N, nonzero: capped), float32 or float64
// (caps integers or booleans). Its rules are in docs/importers.md; its layout and
// writer in scene/hdf5_table.h.
#pragma once

#include <filesystem>

#include "scene/scene.h"

namespace cylcast {

// Fills only scene.cylinders, one a row, and, for a share of several, scene.indices:
// the rows [share.first(N), share.end(N)) alone are read, by hyperslab and in blocks,
// so memory stays about the share's. Every value is checked by scene/cylinder_rules.h:
// "<path>: radius[3] must be > 0, got -1". The file is looked at before HDF5 opens it
// (a regular file holding HDF5's signature), and only the five datasets are read, each
// a hard link of the root group. Throws InputError.
Scene load_hdf5(const std::filesystem::path &path, Share share = {});

}  // namespace cylcast
