// MRtrix .tck tractograms: a text header ("mrtrix tracks", then "key: value" lines to
// "END"), whose "file: . OFFSET" says where the points begin and whose "datatype" how
// each is stored (Float32 or Float64, LE or BE); then x, y, z triplets in world
// millimetres, where three NaNs end a streamline and three infinities end the file.
// The errors are listed in docs/bad-input.md.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "import/streamlines.h"

namespace cylcast {

// The longest header read: MRtrix's own are a few kilobytes, with their command history.
inline constexpr std::size_t kMaxTckHeaderBytes = std::size_t(16) << 20;

// The file's bytes as streamlines. `source` names it in every message:
// "brain.tck: datatype must be Float32LE, Float32BE, Float64LE or Float64BE, got Int16". Throws InputError.
Streamlines parse_tck(std::string_view bytes, const std::string &source);

// Reads the file a piece at a time: no copy of the whole file is held.
Streamlines load_tck(const std::filesystem::path &path);

// The file's points for streamline_share, read again each time it is called.
PointScan tck_scan(const std::filesystem::path &path);

}  // namespace cylcast
