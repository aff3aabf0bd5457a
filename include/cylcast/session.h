// Sessions: the one way from a Scene to images and files. A session holds what it
// renders with (the backend chosen, its renderers, reused from one render to the
// next), the callbacks a front end listens on, and the cancel token it obeys. The
// command line, the Python module and any other front end drive this same path.
//
// Threads: every session is independent, so sessions render on several threads at
// once; the calls of one session are taken one at a time (a second waits). Callbacks
// run on the thread that called the session.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cylcast/distributed.h"
#include "cylcast/error.h"
#include "cylcast/export.h"
#include "cylcast/image.h"
#include "cylcast/scene.h"

namespace cylcast::api {

// automatic: Vulkan on a GPU, else the CPU backend (also where no Vulkan device is
// there, with a warning), as `--backend auto`.
enum class Backend { automatic, vulkan, cpu };

// How far a render is: pixels rendered of all it will render (a turntable's frames
// together; check's two renders together), and the frame it is on.
struct Progress {
    std::uint64_t done = 0;   // pixels
    std::uint64_t total = 0;
    unsigned frame = 0;   // from 0
    unsigned frames = 1;
    bool turntable = false;
    // The share of the work done, from 0 to 1, which the time left is in proportion to:
    // rows differ in cost, so a render weighs them by a sample traced before it
    // (src/render/work_profile.h). `check`, and a scene split, count pixels.
    double work = 0;
};

// The seconds left of a run `elapsed` seconds in, at the rate of its work so far:
// what the command line's bar says. Negative while no work is done.
inline double seconds_left(const Progress &progress, double elapsed) {
    if (!(progress.work > 0)) return -1;
    return elapsed * (1 - std::min(1.0, progress.work)) / progress.work;
}

// A line about a run that still goes on: a likely mistake in the scene (`scene`,
// what Scene::warnings says, with the camera as rendered), no cylinder in view, or
// the backend falling back to the CPU for want of a Vulkan device (`backend`).
struct Warning {
    enum Kind { scene, backend } kind = scene;
    std::string text;
};

struct RenderOptions {
    Backend backend = Backend::automatic;
    unsigned threads = 0;                    // CPU backend and BVH build; 0: one a hardware thread
    std::optional<unsigned> device;          // Vulkan device index, as `cylcast devices` lists them
    bool validate = false;                   // the Khronos validation layer; any message is a RenderError
    double timeout_seconds = 120;            // longest wait for one GPU submission
    unsigned band_rows = 0;                  // rows rendered at a time; 0: as many as fit the band's budget
    const std::atomic<bool> *cancel = nullptr;  // the cancel token: set it (from any thread) to stop with Cancelled
    std::function<void(const Progress &)> progress;
    // Where warnings go; without it, to stderr as "cylcast: warning: TEXT".
    std::function<void(const Warning &)> warning;
    // The scene split (distributed.h): the scene rendered is this rank's share
    // (split_scene), every rank makes the same calls, and rank 0 alone writes files or
    // hands frames over. Not owned; it must outlive the session's renders.
    Exchange *exchange = nullptr;
};

// Where the eye is: the scene's camera (or the framing of a scene without one), seen
// orthographically on request, then orbited: --view and --orthographic.
struct View {
    std::optional<std::array<double, 2>> orbit;  // azimuth, elevation in degrees, each within +-1e6
    bool orthographic = false;
    // A framed scene's margin (--margin): the share of the image's width and of its
    // height left empty on each side, 0 <= margin < 0.5. A scene's own camera ignores it.
    double margin = 0.05;
};

// Lines WIDTH pixels across where the id or the depth jumps, drawn over the colour
// (--outline): 0 < width <= kMaxOutlineWidth, colour linear, each channel in [0, 1].
inline constexpr double kMaxOutlineWidth = 64;
struct Outline {
    double width = 1;
    std::array<float, 3> color{0, 0, 0};
};

// What a render makes: one AOV of one view, or a turntable of `frames` views, the
// eye turning by orbit_degrees over them about the up axis.
struct RenderRequest {
    Aov aov = Aov::color;
    View view;
    unsigned frames = 0;  // 0: one image; N >= 1: a turntable of N frames
    double orbit_degrees = 360;
    std::optional<Outline> outline;  // color only
    bool preview = false;            // files: the id AOV's false colours
    // A turntable's frames to make, first to last (from 0, inclusive): a job array's
    // share, each frame the bytes it has in the whole turntable.
    std::optional<std::array<unsigned, 2>> frame_range;
    // The frames split (distributed.h): asked before each frame, the frame to make next
    // (within frame_range), or nothing when there is none left.
    std::function<std::optional<unsigned>()> next_frame;
    // The rows split, on the rank that encodes: asked for each band of each frame in
    // order (band_plan), that band's records rendered elsewhere, or nothing to render
    // it here.
    std::function<std::optional<Band>(const BandSpec &spec)> band_source;
};

// What a render did, for a front end to report.
struct RenderReport {
    std::string renderer;        // "cpu, 2 threads", "vulkan: llvmpipe (...)"
    std::string backend_choice;  // what Backend::automatic chose and why; empty otherwise
    unsigned width = 0, height = 0, samples = 0, lights = 0;
    std::size_t cylinders = 0;
    unsigned frames_written = 0;
    double build_ms = 0;   // the BVH and the device layout, beside the renderer's set-up
    double render_ms = 0;  // the renderer's set-up beyond the build, and the frames
    double write_ms = 0;   // encoding and writing files
    std::uint64_t memory_estimate = 0;  // bytes this process holds at its peak, estimated
};

// `cylcast check`: the scene rendered by Vulkan and the CPU backend, compared AOV by AOV.
enum class Tolerance { automatic, exact, gpu };  // automatic: exact on lavapipe, gpu elsewhere
struct AovComparison {
    Aov aov = Aov::color;
    std::size_t compared = 0;
    std::size_t identical = 0;       // every channel bit for bit
    std::size_t different = 0;
    double max_difference = 0;       // largest over the channels (ids: 0)
    std::size_t off_silhouette = 0;  // ids: differing pixels that are not a moved silhouette
    bool pass = false;
};
struct CheckResult {
    bool pass = false;
    bool exact = true;         // the tolerance applied
    std::string cpu, vulkan;   // the two renderers, as check prints them
    double cpu_ms = 0, vulkan_ms = 0;
    std::vector<AovComparison> aovs;  // color, id, depth, normal
    RenderReport report;
};

class CYLCAST_API Session {
public:
    explicit Session(const RenderOptions &options = {});
    ~Session();
    Session(const Session &) = delete;
    Session &operator=(const Session &) = delete;

    // Every frame of the request, each handed to `frame` as it is done (k from 0).
    RenderReport render(const Scene &scene, const RenderRequest &request,
                        const std::function<void(unsigned k, Image &&image)> &frame);
    // One image.
    Image render(const Scene &scene, Aov aov = Aov::color, const View &view = {});
    // Every frame written as `cylcast render -o` writes it: to `path`, or for a
    // turntable to the files of the pattern `path` (frame_path). An interrupted
    // turntable keeps the frames written and says which in its Cancelled.
    RenderReport render_to_files(const Scene &scene, const RenderRequest &request, const std::string &path);
    // What render_to_files checks of the request and its files before it renders
    // (check_output, a turntable's pattern, the outline), for a front end to make
    // before it loads the scene; a render_to_files of the same path does not repeat it.
    void check_output(const RenderRequest &request, const std::string &path);
    // The same with the scene handed over: where this was its last copy, its
    // cylinders are freed as soon as they are converted, which lowers the peak.
    RenderReport render_to_files(Scene &&scene, const RenderRequest &request, const std::string &path);
    // The rows split, on a rank that renders for another: the bands `next` deals
    // (nothing: done), each handed to `done` as it is rendered. The scene is built once.
    RenderReport render_bands(const Scene &scene, const RenderRequest &request,
                              const std::function<std::optional<BandSpec>()> &next,
                              const std::function<void(Band &&band)> &done);
    // `cylcast check`, band by band.
    CheckResult check(const Scene &scene, Tolerance tolerance = Tolerance::automatic, const View &view = {});
    // The same with the scene handed over, freed as soon as it is converted.
    CheckResult check(Scene &&scene, Tolerance tolerance = Tolerance::automatic, const View &view = {});
    // `cylcast convert`: the scene as it would be rendered (framed, viewed), as an
    // editable scene file (.json).
    void write_scene(const Scene &scene, const View &view, const std::filesystem::path &path);
    // Frees the renderers now; a RenderError if the validation layer reported any
    // message since the session began, their destruction included (leaks). The
    // destructor does the same without the verdict.
    void close();

private:
    struct State;
    std::unique_ptr<State> state_;
};

// A session of its own for one call.
CYLCAST_API Image render(const Scene &scene, Aov aov = Aov::color, const RenderOptions &options = {});
CYLCAST_API CheckResult check(const Scene &scene, Tolerance tolerance = Tolerance::automatic,
                              const RenderOptions &options = {});

}  // namespace cylcast::api
