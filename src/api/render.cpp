#include <algorithm>
#include <utility>

#include "api/images.h"
#include "api/render_setup.h"
#include "render/frame_setup.h"

namespace cylcast::api {
namespace {

cylcast::Backend internal(Backend backend) {
    return cylcast::Backend(int(backend));
}

// Band by band, as `cylcast render` renders, so that the frame's 32 bytes a pixel are
// never held for the whole image.
Image render_bands(cylcast::Renderer &renderer, const DeviceScene &scene, Aov aov) {
    Image image = blank_image(aov, scene.width(), scene.height());
    renderer.set_scene(scene);
    for (RowRange band : bands(scene.width(), scene.height(), 0, kRenderBandBytes))
        append_band(image, renderer.render_rows(band));
    return image;
}

}  // namespace

// The steps of RenderCommand::run in src/cli/commands.cpp, without the files.
Image render(const Scene &scene, Aov aov, const RenderOptions &options) {
    const RenderShape shape{.band_budget = kRenderBandBytes,
                            .image_channels = aov == Aov::depth ? 1u : 3u,
                            .png = false,
                            .vulkan = options.backend != Backend::cpu,
                            .wide_layout = options.backend != Backend::vulkan,
                            .threads = options.threads};
    cylcast::Scene framed = framed_scene(scene, shape);
    if (aov != Aov::color) keep_centre_rays_only(framed);
    const float reach = ray_origin_reach(framed.camera, framed.image);
    const ValidationWatch validation(options);
    DeviceScene device = prepare_scene(std::move(framed), options.threads, false, reach);
    std::unique_ptr<cylcast::Renderer> renderer = make_renderer(renderer_options(options, internal(options.backend)));
    if (renderer->walks_wide_layout()) add_wide_layout(device);
    renderer->control.cancel = options.cancel;
    Image image;
    keep_on_failure(renderer, [&] { image = render_bands(*renderer, device, aov); });
    renderer.reset();  // the layer reports leaks as the renderer goes
    validation.check();
    return image;
}

}  // namespace cylcast::api
