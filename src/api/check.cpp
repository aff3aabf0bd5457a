#include <memory>
#include <utility>

#include "api/render_setup.h"
#include "image/frame_compare.h"
#include "render/frame_setup.h"
#include "vulkan/vulkan_renderer.h"

namespace cylcast::api {
namespace {

std::unique_ptr<VulkanRenderer> make_vulkan(const RenderOptions &options) {
    try {
        return std::make_unique<VulkanRenderer>(renderer_options(options, cylcast::Backend::vulkan).vulkan);
    } catch (const NoDeviceError &e) {
        throw NoDeviceError(std::string("check needs a Vulkan device: ") + e.what());
    }
}

// Band by band, so that a 16384x16384 check holds two bands, not two images.
void compare_bands(cylcast::Renderer &vulkan, cylcast::Renderer &cpu, const DeviceScene &scene,
                   FrameComparison &comparison) {
    vulkan.set_scene(scene);
    cpu.set_scene(scene);
    for (RowRange band : bands(scene.width(), scene.height())) {
        const RowRange rows = FrameComparison::rows_for(band, scene.height());
        const Frame gpu = vulkan.render_rows(rows);
        comparison.add(cpu.render_rows(rows), gpu, band);
    }
}

CheckResult result_of(const FrameComparison &comparison, bool exact) {
    CheckResult result{comparison.pass(), exact, {}, {}, {}};
    for (const cylcast::AovComparison &r : comparison.results()) {
        result.aovs.push_back({Aov(int(r.aov)), r.stats.compared, r.stats.identical, r.stats.different,
                               r.stats.max_difference, r.stats.off_silhouette, r.pass});
    }
    return result;
}

}  // namespace

// The steps of CheckCommand::run in src/cli/commands.cpp, without the printing.
CheckResult check(const Scene &scene, Tolerance tolerance, const RenderOptions &options) {
    const RenderShape shape{.bands_held = 2, .vulkan = true, .wide_layout = true, .compares = true,
                            .threads = options.threads};
    const ValidationWatch validation(options);
    DeviceScene device = prepare_scene(framed_scene(scene, shape), options.threads, true);
    std::unique_ptr<VulkanRenderer> vulkan = make_vulkan(options);
    const std::unique_ptr<cylcast::Renderer> cpu = make_renderer(renderer_options(options, cylcast::Backend::cpu));
    vulkan->control.cancel = options.cancel;
    cpu->control.cancel = options.cancel;
    const bool exact = tolerance == Tolerance::exact || (tolerance == Tolerance::automatic && vulkan->is_lavapipe());
    FrameComparison comparison(cylcast::Tolerance{.exact = exact});
    keep_on_failure(vulkan, [&] { compare_bands(*vulkan, *cpu, device, comparison); });
    CheckResult result = result_of(comparison, exact);
    result.vulkan = vulkan->description();
    result.cpu = cpu->description();
    vulkan.reset();
    validation.check();
    return result;
}

}  // namespace cylcast::api
