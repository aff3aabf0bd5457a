#include "cylcast/tools.h"

#include <string>

#include "api/guard.h"
#include "cylcast/distributed.h"
#include "frame/frame.h"
#include "image/image_diff.h"
#include "image/image_file.h"
#include "scene/scene_writer.h"
#include "session/backends.h"
#include "util/output_file.h"
#include "vulkan/vk_context.h"

namespace cylcast::api {
namespace {

// An id image's ids, or an InputError naming its file.
std::vector<std::uint32_t> ids_of(const cylcast::Image &image, const std::filesystem::path &path) {
    try {
        return decode_ids(image);
    } catch (const cylcast::InputError &e) {
        throw cylcast::InputError(path.string() + ": " + e.what());
    }
}

std::string size_of(const cylcast::Image &i) {
    return std::to_string(i.width) + "x" + std::to_string(i.height);
}

}  // namespace

std::vector<DeviceInfo> devices(bool validate) {
    return guarded([&] {
        RenderOptions options;
        options.validate = validate;
        std::vector<DeviceInfo> out;
        std::shared_ptr<const ValidationLog> log;
        {
            const Instance instance(session::validation_wanted(options));
            log = instance.validation_log();
            const std::vector<PhysicalDeviceInfo> found = instance.physical_devices();
            const unsigned chosen = default_device(found);
            for (unsigned i = 0; i < found.size(); ++i) {
                const PhysicalDeviceInfo &d = found[i];
                const char *why = d.unusable();
                out.push_back({d.name, device_type_name(d.type), VK_API_VERSION_MAJOR(d.api_version),
                               VK_API_VERSION_MINOR(d.api_version), VK_API_VERSION_PATCH(d.api_version),
                               why != nullptr ? why : "", i == chosen});
            }
        }  // destroyed before the verdict, which counts what it reports as it goes
        if (log->count() > 0) {
            throw cylcast::RenderError("the Vulkan validation layer reported " + std::to_string(log->count()) +
                                       " message(s)");
        }
        return out;
    });
}

DiffResult diff_files(const std::filesystem::path &a_path, const std::filesystem::path &b_path,
                      const DiffOptions &options) {
    return guarded([&] {
        if (!options.heat_map.empty()) check_output_path(options.heat_map);
        const cylcast::Image a = read_image(a_path), b = read_image(b_path);
        if (a.width != b.width || a.height != b.height) {
            throw cylcast::InputError(a_path.string() + " is " + size_of(a) + " but " + b_path.string() + " is " +
                                      size_of(b));
        }
        const DiffStats s = options.ids ? diff_ids(a.width, a.height, ids_of(a, a_path), ids_of(b, b_path))
                                        : diff_values(a, b, options.tolerance);
        if (!options.heat_map.empty()) write_image(options.heat_map, heat_map(a, b), options.cancel);
        return DiffResult{s.compared, s.identical, s.different, s.max_difference, s.beyond, s.off_silhouette};
    });
}

std::string frame_path(const std::string &pattern, unsigned frame) {
    return guarded([&] { return frame_file_path(pattern, frame); });
}

void check_scene_output(const std::filesystem::path &path) {
    guarded([&] { check_scene_output_path(path); });
}

std::vector<BandSpec> band_plan(unsigned width, unsigned height, unsigned band_rows) {
    return guarded([&] {
        std::vector<BandSpec> plan;
        for (RowRange band : bands(width, height, band_rows, kRenderBandBytes)) plan.push_back({0, band.first, band.count});
        return plan;
    });
}

void discard_pending_outputs() noexcept {
    discard_pending_temporary();
}

}  // namespace cylcast::api
