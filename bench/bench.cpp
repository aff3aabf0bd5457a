// cylcast_bench: ray-casting throughput of both backends on random scenes, and the
// fixed costs of the Vulkan path. A program that prints its figures, not a test.
//
//   build/cylcast_bench                 # N = 1, 100, 10^4, 10^6 at 1920x1080, 1 spp
//   build/cylcast_bench --counts 1,256 --width 640 --height 360
//   build/cylcast_bench --tubes 1000000 # streamlines drawn flat, with round joints, as cones
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "cpu/cpu_renderer.h"
#include "util/stopwatch.h"
#include "vulkan/vulkan_renderer.h"

namespace {

using namespace cylcast;
// N cylinders of random direction in a 20-unit box that fills the view, sized so
// that the picture is about as full at every N, one directional light, shadows on.
Scene random_scene(int count, int width, int height) {
    Scene s;
    s.image = {width, height, 1};
    s.camera.eye = {0, 0, 32};
    s.camera.fov_degrees = 40;
    s.lights = {{{-1, -2, -1.5f}, {1, 1, 1}}};
    std::mt19937 rng(2026);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int i = 0; i < count; ++i) {
        CylinderDesc c;
        c.base = {u(rng) * 10, u(rng) * 10, u(rng) * 10};
        glm::vec3 dir(u(rng), u(rng), u(rng));
        float scale = std::sqrt(100.0f / float(std::max(count, 100)));
        c.top = c.base + dir * (count == 1 ? 6.0f : 1.5f * scale) + glm::vec3(0.001f);
        c.radius = count == 1 ? 3.0f : (0.1f + 0.2f * (u(rng) + 1)) * scale;
        c.color = {0.5f + 0.4f * u(rng), 0.5f + 0.4f * u(rng), 0.5f + 0.4f * u(rng)};
        c.ends = i % 4 != 0 ? kCapped : kOpen;
        s.cylinders.push_back(c);
    }
    return s;
}

// How the streamlines of --tubes are drawn: today's flat-capped cylinders; one radius
// with every end round, so each joint is a ball the two pieces share; and cones whose
// radius changes from point to point, also with round joints.
enum class TubeDrawing { flat, round, cone };
const char *const kTubeDrawings[] = {"flat", "round", "cone"};

// bench/peers.py's streamlines: lines of 100 steps of 0.25 that turn a little at
// every step and bounce off the walls of a 32 x 18 x 18 box, coloured by direction,
// with a radius that covers the picture about 1.5 times over.
Scene streamline_scene(int count, int width, int height, TubeDrawing drawing) {
    Scene s;
    s.image = {width, height, 1};
    s.camera.eye = {0, 0, 34};
    s.camera.fov_degrees = 40;
    s.lights = {{{-1, -2, -1.5f}, {1, 1, 1}}};
    const glm::vec3 half(16, 9, 9);
    const float step = 0.25f, radius = float(1.5 * 32 * 18 / (count * step * 3.14159265 / 2));
    std::mt19937 rng(2026);
    std::uniform_real_distribution<float> u(-1, 1);
    auto unit_vector = [&] { return glm::normalize(glm::vec3(u(rng), u(rng), u(rng)) + glm::vec3(1e-6f)); };
    auto radius_at = [&](int point) { return drawing == TubeDrawing::cone ? radius * (1 + 0.3f * std::sin(0.4f * float(point))) : radius; };
    while (int(s.cylinders.size()) < count) {
        glm::vec3 p(u(rng) * half.x, u(rng) * half.y, u(rng) * half.z), d = unit_vector();
        const std::uint32_t object = std::uint32_t(s.cylinders.size() / 100);
        for (int k = 0; k < 100 && int(s.cylinders.size()) < count; ++k) {
            d = glm::normalize(d + 0.35f * unit_vector());
            glm::vec3 q = p + step * d;
            for (int a = 0; a < 3; ++a) {
                if (std::abs(q[a]) > half[a]) d[a] = -d[a], q[a] = p[a] + step * d[a];
            }
            CylinderDesc c;
            c.base = p, c.top = q, c.radius = radius_at(k), c.color = glm::vec3(0.15f) + 0.8f * glm::abs(d);
            if (drawing != TubeDrawing::flat) c.top_radius = radius_at(k + 1), c.ends = {End::round, End::round}, c.object = object;
            if (p != q) s.cylinders.push_back(c);
            p = q;
        }
    }
    return s;
}

std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    }
    return "unknown CPU";
}

struct Rays {
    double camera = 0;
    double shadow = 0;     // one per hit pixel and light (an upper bound: those facing away are skipped)
    double occlusion = 0;  // the ambient occlusion rays of each hit pixel (an upper bound, as above)
};

Rays count_rays(const Frame &f, const DeviceScene &scene) {
    Rays r;
    r.camera = double(f.pixels.size()) * kernel::sample_count(scene.frame);
    for (const kernel::PixelOut &p : f.pixels) {
        r.shadow += p.id != 0 ? scene.frame.light_count : 0;
        r.occlusion += p.id != 0 ? scene.frame.occlusion_rays : 0;
    }
    return r;
}

void print_row(int n, const char *backend, double build_ms, double total_ms, double trace_ms, const Rays &rays,
               const char *same) {
    double rays_per_s = (rays.camera + rays.shadow + rays.occlusion) / (trace_ms / 1000);
    std::printf("%8d  %-11s %9.1f %10.1f %10.1f %9.2f   %s\n", n, backend, build_ms, total_ms, trace_ms,
                rays_per_s / 1e6, same);
}

// The scene again with `rays` occlusion rays a hit, on the renderers that rendered it
// plain: the rows say what the occlusion costs, over the plain rows' trace times.
void print_occlusion_rows(int n, int rays, DeviceScene &scene, VulkanRenderer &vulkan, CpuRenderer &cpu,
                          double vulkan_plain_ms, double cpu_plain_ms) {
    scene.frame.occlusion_rays = unsigned(rays);
    scene.frame.occlusion_reach = float(scene.bounds.radius * kAutomaticOcclusionShare);
    Stopwatch watch;
    Frame gpu = vulkan.render(scene);
    double vulkan_total = watch.milliseconds();
    watch.restart();
    Frame reference = cpu.render(scene);
    double cpu_ms = watch.milliseconds();
    bool same = std::memcmp(gpu.pixels.data(), reference.pixels.data(), gpu.pixels.size() * sizeof(kernel::PixelOut)) == 0;
    Rays counted = count_rays(reference, scene);
    const std::string label = "+ao" + std::to_string(rays);
    char vulkan_note[64], cpu_note[64];
    std::snprintf(vulkan_note, sizeof vulkan_note, "%s, %.2fx", same ? "identical" : "DIFFERENT",
                  vulkan.timings().trace / vulkan_plain_ms);
    std::snprintf(cpu_note, sizeof cpu_note, "%.2fx", cpu_ms / cpu_plain_ms);
    print_row(n, ("vulkan" + label).c_str(), 0, vulkan_total, vulkan.timings().trace, counted, vulkan_note);
    print_row(n, ("cpu" + label).c_str(), 0, cpu_ms, cpu_ms, counted, cpu_note);
    scene.frame.occlusion_rays = 0;
}

// The streamlines drawn each way on both backends: what round joints and cones cost
// over flat cylinders, trace against trace.
void print_tube_rows(int n, int width, int height, CpuRenderer &cpu) {
    std::printf("\n--tubes: %d streamline segments at %dx%d, 1 spp, shadows; 'x' is the trace over flat's\n", n, width,
                height);
    std::printf("%-7s %-8s %9s %10s %10s   %s\n", "drawing", "backend", "build ms", "total ms", "trace ms", "");
    double flat_vulkan = 0, flat_cpu = 0;
    for (TubeDrawing drawing : {TubeDrawing::flat, TubeDrawing::round, TubeDrawing::cone}) {
        Stopwatch watch;
        DeviceScene scene = prepare_scene(streamline_scene(n, width, height, drawing));
        const double build_ms = watch.milliseconds();
        watch.restart();
        VulkanRenderer vulkan{VulkanOptions{}};
        Frame gpu = vulkan.render(scene);
        const double vulkan_total = watch.milliseconds(), vulkan_trace = vulkan.timings().trace;
        watch.restart();
        Frame reference = cpu.render(scene);
        const double cpu_ms = watch.milliseconds();
        const bool same = std::memcmp(gpu.pixels.data(), reference.pixels.data(),
                                      gpu.pixels.size() * sizeof(kernel::PixelOut)) == 0;
        if (drawing == TubeDrawing::flat) flat_vulkan = vulkan_trace, flat_cpu = cpu_ms;
        const char *name = kTubeDrawings[int(drawing)];
        std::printf("%-7s %-8s %9.1f %10.1f %10.1f   %.2fx, %s\n", name, "vulkan", build_ms, vulkan_total, vulkan_trace,
                    vulkan_trace / flat_vulkan, same ? "identical" : "DIFFERENT");
        std::printf("%-7s %-8s %9.1f %10.1f %10.1f   %.2fx\n", name, "cpu", build_ms, cpu_ms, cpu_ms, cpu_ms / flat_cpu);
    }
}

}  // namespace

int main(int argc, char **argv) {
    CLI::App app{"cylcast benchmark: both backends on random scenes of N cylinders"};
    std::vector<int> counts{1, 100, 10000, 1000000};
    int width = 1920, height = 1080;
    unsigned threads = 0;
    int occlusion = 0;
    app.add_option("--counts", counts, "Cylinder counts")->delimiter(',');
    app.add_option("--ao", occlusion, "Also render each scene with this many ambient occlusion rays a pixel, at the "
                   "automatic distance, and print those rows beside the plain ones")
        ->check(CLI::Range(1, kMaxOcclusionSamples));
    app.add_option("--width", width)->check(CLI::Range(1, 16384));
    app.add_option("--height", height)->check(CLI::Range(1, 16384));
    app.add_option("--threads", threads, "CPU backend threads (default: all)");
    int tubes = 0;
    app.add_option("--tubes", tubes, "Only the streamline table: this many segments drawn flat, with round joints "
                   "and as cones, on both backends")
        ->check(CLI::Range(1, int(kMaxCylinders)));
    CLI11_PARSE(app, argc, argv);
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // rows appear as they are measured, also into a file

    try {
        CpuRenderer cpu(threads);
        std::printf("cylcast_bench: %dx%d, 1 spp, 1 directional light with shadows, random cylinders in a 20-unit box\n",
                    width, height);
        std::printf("machine: %s, %u hardware threads; %s\n", cpu_model().c_str(), std::thread::hardware_concurrency(),
                    cpu.description().c_str());
        std::printf("build: device layout and BVH; total: the render with its set-up; trace: the submissions alone\n");
        std::printf("Mrays/s counts camera rays and one shadow ray per hit pixel, over the trace time\n");
        if (occlusion > 0) {
            std::printf("+ao%d rows: the same scene with %d ambient occlusion rays a hit pixel (counted in Mrays/s), "
                        "reach %.1f%% of the bounding radius; 'x' is their trace time over the plain row's\n",
                        occlusion, occlusion, 100 * kAutomaticOcclusionShare);
        }
        if (tubes > 0) {
            print_tube_rows(tubes, width, height, cpu);
            return 0;
        }
        std::printf("\n");
        std::printf("%8s  %-11s %9s %10s %10s %9s   %s\n", "N", "backend", "build ms", "total ms", "trace ms", "Mrays/s",
                    "frames");
        std::vector<std::string> fixed;
        for (int n : counts) {
            Stopwatch watch;
            DeviceScene scene = prepare_scene(random_scene(n, width, height));
            double build_ms = watch.milliseconds();

            watch.restart();
            VulkanRenderer vulkan{VulkanOptions{}};
            Frame gpu = vulkan.render(scene);
            double vulkan_total = watch.milliseconds();
            const VulkanTimings t = vulkan.timings();

            watch.restart();
            Frame reference = cpu.render(scene);
            double cpu_ms = watch.milliseconds();

            bool same = std::memcmp(gpu.pixels.data(), reference.pixels.data(),
                                    gpu.pixels.size() * sizeof(kernel::PixelOut)) == 0;
            Rays rays = count_rays(reference, scene);
            print_row(n, "vulkan", build_ms, vulkan_total, t.trace, rays, same ? "identical" : "DIFFERENT");
            print_row(n, "cpu", build_ms, cpu_ms, cpu_ms, rays, "");
            if (occlusion > 0) print_occlusion_rows(n, occlusion, scene, vulkan, cpu, t.trace, cpu_ms);
            char line[512];
            std::snprintf(line, sizeof line,
                          "%8d  instance %.1f, device %.1f, pipeline %.1f, upload %.1f, first dispatch %.1f, "
                          "readback %.1f ms, %llu submissions  (%s)",
                          n, t.instance, t.device, t.pipeline, t.upload, t.first_dispatch, t.readback,
                          static_cast<unsigned long long>(t.submissions), vulkan.description().c_str());
            fixed.push_back(line);
        }
        std::printf("\nVulkan fixed costs:\n");
        for (const std::string &line : fixed) std::printf("%s\n", line.c_str());
    } catch (const std::exception &e) {
        std::fprintf(stderr, "cylcast_bench: %s\n", e.what());
        return 3;
    }
    return 0;
}
