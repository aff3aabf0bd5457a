// What front ends need beside rendering: the Vulkan devices, image comparison, the
// file names of a turntable, and the clean-up a signal handler can do.
#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cylcast/export.h"

namespace cylcast::api {

// `cylcast devices`: every Vulkan device, as --device numbers them.
struct DeviceInfo {
    std::string name;
    std::string type;         // "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other"
    unsigned api_major = 0, api_minor = 0, api_patch = 0;
    std::string unusable;     // why cylcast cannot run on it; empty where it can
    bool is_default = false;  // the one used without --device
};
CYLCAST_API std::vector<DeviceInfo> devices(bool validate = false);

// `cylcast diff`: two image files of the same size compared pixel by pixel.
struct DiffOptions {
    bool ids = false;        // id images: a difference is on a silhouette or off it
    double tolerance = 0;    // largest per-channel difference that counts as equal, in file units
    std::string heat_map;    // where set, a .png of the differences
    const std::atomic<bool> *cancel = nullptr;
};
struct DiffResult {
    std::size_t compared = 0, identical = 0, different = 0;
    double max_difference = 0;
    std::size_t beyond = 0;          // pixels with a channel beyond the tolerance
    std::size_t off_silhouette = 0;  // ids: differing pixels that are not a moved silhouette
};
CYLCAST_API DiffResult diff_files(const std::filesystem::path &a, const std::filesystem::path &b,
                                  const DiffOptions &options = {});

// The file of frame `frame` of a turntable: `pattern` holds one %d or %0Nd (N of one
// or two digits), %% for a percent sign. InputError for anything else.
CYLCAST_API std::string frame_path(const std::string &pattern, unsigned frame);

// InputError unless `path` ends in .json and a file can be made there: what
// Session::write_scene checks first, for a front end to check before the load.
CYLCAST_API void check_scene_output(const std::filesystem::path &path);

// Unlinks the temporary files being written. Async-signal-safe: for a signal handler
// that ends the process, which would leave them behind.
CYLCAST_API void discard_pending_outputs() noexcept;

}  // namespace cylcast::api
