// A helix built from arrays, as one tube through its points (cones with round joints,
// so no seam shows where its pieces meet), rendered and saved: `helix OUT.png [TURNS]`.
// Prints the share of the image the helix covers, from the id AOV.
#include <cylcast/cylcast.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <cstdio>
#include <string>
#include <vector>

namespace api = cylcast::api;

int main(int argc, char **argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: helix OUT.png [TURNS]\n");
        return 2;
    }
    const int turns = argc > 2 ? std::stoi(argv[2]) : 3;
    const int n = 40 * turns;  // pieces, from one point of the helix to the next
    std::vector<float> points, color;
    for (int i = 0; i <= n; ++i) {
        const double t = 2 * std::numbers::pi * turns * i / n;
        points.insert(points.end(), {float(std::cos(t)), float(t / 8), float(std::sin(t))});
        color.insert(color.end(), {float(i) / float(n), 0.3f, 1 - float(i) / float(n)});
    }
    const std::vector<std::int64_t> offsets{0, n + 1};  // one tube: points 0 to n
    const std::vector<float> radius(std::size_t(n + 1), 0.08f);
    try {
        const api::Scene scene = api::Scene::from_arrays(
            {}, {api::ArrayView(points, 3), api::ArrayView(offsets), api::ArrayView(radius, 1), api::ArrayView(color, 3)},
            R"({"image": {"width": 320, "height": 240, "spp": 4}, "background": [1, 1, 1],
                "lights": [{"direction": [-1, -2, -1]}]})");
        api::save(api::render(scene), argv[1]);
        const api::Image ids = api::render(scene, api::Aov::id, {.backend = api::Backend::cpu});
        std::size_t covered = 0;
        for (std::uint32_t id : ids.ids) covered += id != 0;
        std::printf("%s: %ux%u, %zu cylinders, %.1f%% of the pixels covered\n", argv[1], scene.width(), scene.height(),
                    scene.cylinder_count(), 100.0 * double(covered) / double(ids.ids.size()));
    } catch (const api::InputError &e) {
        std::fprintf(stderr, "helix: %s\n", e.what());
        return 2;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "helix: error: %s\n", e.what());
        return 3;
    }
}
