// TrackVis .trk tractograms: a 1000-byte header in either byte order (told apart by its
// hdr_size, 1000), then each streamline as a point count, its points (x, y, z and the
// header's per-point scalars, 32-bit floats) and its per-streamline properties. The
// points are in "voxel-mm" (voxel indices times voxel sizes, from a voxel's corner);
// they are taken to world millimetres (RAS+) as nibabel takes them: to voxel centres,
// to the orientation of vox_to_ras if the header's voxel_order differs, then by
// vox_to_ras. Scalars and properties are read and skipped. docs/importers.md.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "import/streamlines.h"

namespace cylcast {

inline constexpr std::size_t kTrkHeaderBytes = 1000;

// `warnings`, where given, gets what nibabel also warns of: a vox_to_ras not recorded
// (taken as the identity) or a voxel_order not given (taken as LPS).
// Throws InputError naming `source`: "brain.trk: hdr_size must be 1000 in either byte order, got 1001".
Streamlines parse_trk(std::string_view bytes, const std::string &source, std::vector<std::string> *warnings = nullptr);
Streamlines load_trk(const std::filesystem::path &path, std::vector<std::string> *warnings = nullptr);

// The file's points for streamline_share, read again each time it is called.
PointScan trk_scan(const std::filesystem::path &path);

}  // namespace cylcast
