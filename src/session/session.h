// The one render pipeline: from an api::Scene to frames, files and comparisons,
// holding the bands, the progress, cancellation and timeouts, turntables, outlines,
// check's comparison, the backend choice and its fallback, and renderer reuse. The
// public API (src/api/session.cpp) is a thin layer over it that turns its errors into
// the public ones; the command line and the Python module drive that.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "cylcast/scene.h"
#include "cylcast/session.h"
#include "render/backends.h"
#include "session/backends.h"

namespace cylcast::session {

// Where a render's frames go: handed over as images, or written to files (`path`, a
// pattern for a turntable, as `cylcast render -o` takes it); or, for the rows split,
// no frame at all but the bands `next_band` deals, each handed to `band` as records.
struct Output {
    std::function<void(unsigned k, api::Image &&image)> images;
    std::string path;
    std::function<std::optional<api::BandSpec>()> next_band;
    std::function<void(api::Band &&band)> band;
};

class RenderSession {
public:
    explicit RenderSession(const api::RenderOptions &options);
    ~RenderSession();
    RenderSession(const RenderSession &) = delete;
    RenderSession &operator=(const RenderSession &) = delete;

    // `consume`: the caller holds the scene's only reference and hands it over, so
    // its cylinders are freed as soon as they are converted (a large scene's peak).
    api::RenderReport render(const api::Scene &scene, bool consume, const api::RenderRequest &request,
                             const Output &output);
    // Checks the request's files (a probe file made and removed beside the first);
    // remembered, so that the render of the same path does not probe again.
    void check_output(const api::RenderRequest &request, const std::string &path);
    api::CheckResult check(const api::Scene &scene, bool consume, api::Tolerance tolerance, const api::View &view);
    void write_scene(const api::Scene &scene, const api::View &view, const std::filesystem::path &path);
    // Frees the renderers; a RenderError if the validation layer reported anything
    // since the session began, their destruction included (leaks).
    void close();

private:
    struct Renderers;
    bool speaks() const;
    void warn(api::Warning::Kind kind, const std::string &text) const;
    void check_cancelled() const;
    void check_validation() const;

    api::RenderOptions options_;
    ValidationLogs logs_;  // before the registry, whose makers add to it
    BackendRegistry registry_;
    std::unique_ptr<Renderers> renderers_;
    std::string checked_output_;  // the path check_output last passed
};

}  // namespace cylcast::session
