// What render() and check() share: the renderers as the options ask for them, the
// validation layer's verdict, and renderers kept past a failure.
#pragma once

#include <cstddef>
#include <memory>

#include "cylcast/cylcast.h"
#include "render/renderer.h"
#include "render/resource_limits.h"
#include "scene/scene.h"
#include "util/error.h"

namespace cylcast::api {

cylcast::RendererOptions renderer_options(const RenderOptions &options, cylcast::Backend backend);

// The scene as the command line renders it: checked against the limits of
// render/resource_limits.h and framed where it states no camera.
cylcast::Scene framed_scene(const Scene &scene, const RenderShape &shape);

// Messages of the validation layer drawn from its making to check(): a RenderError
// if any, as the command line fails a run that drew one.
class ValidationWatch {
public:
    explicit ValidationWatch(const RenderOptions &options);
    void check() const;

private:
    bool on_;
    std::size_t before_;
};

// A renderer whose render failed may have left work on the device (past the
// timeout): it is kept, never destroyed under the device, until the process exits.
void keep(std::unique_ptr<cylcast::Renderer> renderer);

// Runs `work`, keeping `renderer` if it fails. A cancelled render has waited for its
// last submission: that renderer is freed as usual, so a Python session that is
// interrupted again and again holds no renderers.
template <class R, class Work>
void keep_on_failure(std::unique_ptr<R> &renderer, Work work) {
    try {
        work();
    } catch (const Cancelled &) {
        throw;
    } catch (...) {
        keep(std::move(renderer));
        throw;
    }
}

}  // namespace cylcast::api
