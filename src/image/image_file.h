// Image files: 8-bit PNG (stb) and 32-bit float PFM, chosen by the extension.
// Writes go to a temporary file beside the target, renamed over it only when
// complete: a failed or interrupted run never leaves a partial file or clobbers an
// old one (util/output_file.h).
#pragma once

#include <atomic>
#include <filesystem>

#include "image/image.h"

namespace cylcast {

enum class FileFormat { png, pfm };

// .png or .pfm (any case); anything else is an InputError naming the path.
FileFormat file_format(const std::filesystem::path &path);

// The format, and that a file can be created beside the file `path` names (through
// its symbolic links): checked before a render, so that a missing or read-only folder
// is reported before the work, not after it. Throws InputError naming the path.
FileFormat check_output_path(const std::filesystem::path &path);

// Throws Cancelled, and writes nothing, when `cancel` is set at any time before the
// rename: it is watched while the image is encoded and written.
void write_image(const std::filesystem::path &path, Image image, const std::atomic<bool> *cancel = nullptr);
// Files of up to 4 GiB, the largest that cylcast writes with room to spare.
Image read_image(const std::filesystem::path &path);
// The bytes of a file read_image has read, `path` naming it in every InputError:
// what tests/fuzz/image_fuzz.cpp gives bytes that no file holds.
Image decode_image(const std::string &bytes, FileFormat format, const std::filesystem::path &path);

}  // namespace cylcast
