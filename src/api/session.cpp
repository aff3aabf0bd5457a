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

    template <class Work>
    auto call(Work &&work) {
        const std::lock_guard<std::mutex> hold(lock);
        return guarded([&] { return work(session); });
    }

    std::mutex lock;
    session::RenderSession session;
};

namespace {

// A scene handed over may be consumed where the caller held its last copy.
bool last_copy(const Scene &held) {
    return held.data_use_count() == 1;
}

}  // namespace

Session::Session(const RenderOptions &options)
    : state_(guarded([&] { return std::make_unique<State>(options); })) {}

Session::~Session() = default;

RenderReport Session::render(const Scene &scene, const RenderRequest &request,
                             const std::function<void(unsigned k, Image &&image)> &frame) {
    return state_->call([&](session::RenderSession &s) { return s.render(scene, false, request, {frame, {}}); });
}

Image Session::render(const Scene &scene, Aov aov, const View &view) {
    Image out;
    render(scene, {.aov = aov, .view = view}, [&](unsigned, Image &&image) { out = std::move(image); });
    return out;
}

RenderReport Session::render_to_files(const Scene &scene, const RenderRequest &request, const std::string &path) {
    return state_->call([&](session::RenderSession &s) { return s.render(scene, false, request, {{}, path}); });
}

RenderReport Session::render_to_files(Scene &&scene, const RenderRequest &request, const std::string &path) {
    const Scene held = std::move(scene);
    return state_->call([&](session::RenderSession &s) { return s.render(held, last_copy(held), request, {{}, path}); });
}

RenderReport Session::render_bands(const Scene &scene, const RenderRequest &request,
                                   const std::function<std::optional<BandSpec>()> &next,
                                   const std::function<void(Band &&band)> &done) {
    return state_->call([&](session::RenderSession &s) { return s.render(scene, false, request, {{}, {}, next, done}); });
}

void Session::check_output(const RenderRequest &request, const std::string &path) {
    state_->call([&](session::RenderSession &s) { s.check_output(request, path); });
}

CheckResult Session::check(const Scene &scene, Tolerance tolerance, const View &view) {
    return state_->call([&](session::RenderSession &s) { return s.check(scene, false, tolerance, view); });
}

CheckResult Session::check(Scene &&scene, Tolerance tolerance, const View &view) {
    const Scene held = std::move(scene);
    return state_->call([&](session::RenderSession &s) { return s.check(held, last_copy(held), tolerance, view); });
}

void Session::write_scene(const Scene &scene, const View &view, const std::filesystem::path &path) {
    state_->call([&](session::RenderSession &s) { s.write_scene(scene, view, path); });
}

void Session::close() {
    state_->call([](session::RenderSession &s) { s.close(); });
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
