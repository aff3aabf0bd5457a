#include "cylcast/session.h"

#include <mutex>
#include <utility>

#include "api/guard.h"
#include "session/scene_data.h"
#include "session/session.h"

namespace cylcast::api {

// One call at a time: the session's renderers and callbacks are not shared.
struct Session::State {
    explicit State(const RenderOptions &options) : session(options) {}
    std::mutex lock;
    session::RenderSession session;
};

Session::Session(const RenderOptions &options)
    : state_(guarded([&] { return std::make_unique<State>(options); })) {}

Session::~Session() = default;

RenderReport Session::render(const Scene &scene, const RenderRequest &request,
                             const std::function<void(unsigned k, Image &&image)> &frame) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    return guarded([&] { return state_->session.render(scene, false, request, {frame, {}}); });
}

Image Session::render(const Scene &scene, Aov aov, const View &view) {
    Image out;
    render(scene, {.aov = aov, .view = view}, [&](unsigned, Image &&image) { out = std::move(image); });
    return out;
}

RenderReport Session::render_to_files(const Scene &scene, const RenderRequest &request, const std::string &path) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    return guarded([&] { return state_->session.render(scene, false, request, {{}, path}); });
}

RenderReport Session::render_to_files(Scene &&scene, const RenderRequest &request, const std::string &path) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    const Scene held = std::move(scene);
    const bool only_reference = held.data_use_count() == 1;
    return guarded([&] { return state_->session.render(held, only_reference, request, {{}, path}); });
}

void Session::check_output(const RenderRequest &request, const std::string &path) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    guarded([&] { state_->session.check_output(request, path); });
}

CheckResult Session::check(const Scene &scene, Tolerance tolerance, const View &view) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    return guarded([&] { return state_->session.check(scene, false, tolerance, view); });
}

CheckResult Session::check(Scene &&scene, Tolerance tolerance, const View &view) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    const Scene held = std::move(scene);
    const bool only_reference = held.data_use_count() == 1;
    return guarded([&] { return state_->session.check(held, only_reference, tolerance, view); });
}

void Session::write_scene(const Scene &scene, const View &view, const std::filesystem::path &path) {
    const std::lock_guard<std::mutex> hold(state_->lock);
    guarded([&] { state_->session.write_scene(scene, view, path); });
}

void Session::close() {
    const std::lock_guard<std::mutex> hold(state_->lock);
    guarded([&] { state_->session.close(); });
}

Image render(const Scene &scene, Aov aov, const RenderOptions &options) {
    Session session(options);
    Image image = session.render(scene, aov);
    session.close();
    return image;
}

CheckResult check(const Scene &scene, Tolerance tolerance, const RenderOptions &options) {
    Session session(options);
    CheckResult result = session.check(scene, tolerance);
    session.close();
    return result;
}

}  // namespace cylcast::api
