// Scenes built in code for the renderer tests.
#pragma once

#include <random>

#include "scene/scene.h"

namespace cylcast::test {

inline Scene empty_scene(int width, int height) {
    Scene s;
    s.image = {width, height, 1};
    s.camera.eye = {0, 0, 10};
    s.camera.target = {0, 0, 0};
    return s;
}

inline CylinderDesc cylinder(glm::vec3 base, glm::vec3 top, float radius, bool caps = true,
                             glm::vec3 color = {0.8f, 0.4f, 0.2f}) {
    CylinderDesc c;
    c.base = base;
    c.top = top;
    c.radius = radius;
    c.ends = caps ? kCapped : kOpen;
    c.color = color;
    return c;
}

// `count` cylinders in a box, with the `front` last ones larger and nearer the
// camera, so that the highest ids are visible; half are open tubes.
inline Scene random_scene(int count, int front, int width, int height, unsigned seed, int lights = 2) {
    Scene s = empty_scene(width, height);
    s.camera.eye = {0, 0, 30};
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int i = 0; i < lights; ++i) {
        float strength = 1.0f / float(lights);
        s.lights.push_back({{u(rng), -1.5f, u(rng) - 1}, {strength, strength, 0.9f * strength}});
    }
    for (int i = 0; i < count; ++i) {
        bool in_front = i >= count - front;
        float spread = in_front ? 8.0f : 10.0f;
        glm::vec3 base(u(rng) * spread, u(rng) * spread, in_front ? 5 + u(rng) * 2 : u(rng) * 5 - 5);
        glm::vec3 dir(u(rng), u(rng), u(rng));
        float length = in_front ? 2.0f : 0.3f;
        float radius = in_front ? 0.3f : 0.05f;
        glm::vec3 color(0.5f + 0.5f * u(rng), 0.5f + 0.5f * u(rng), 0.5f + 0.5f * u(rng));
        s.cylinders.push_back(cylinder(base, base + dir * length + glm::vec3(0, 0.01f, 0), radius, i % 2 == 0, color));
    }
    return s;
}

// random_scene's cylinders made every shape in turn: round ends, cones to a point or
// not, spheres, one round and one flat or open end, and today's cylinders between.
inline Scene random_shapes_scene(int count, int front, int width, int height, unsigned seed) {
    Scene s = random_scene(count, front, width, height, seed);
    std::mt19937 rng(seed + 1);
    std::uniform_real_distribution<float> u(0, 1);
    const Ends kinds[] = {{End::round, End::round}, kCapped, {End::round, End::flat}, {End::open, End::round},
                          kOpen, {End::flat, End::open}};
    for (std::size_t i = 0; i < s.cylinders.size(); ++i) {
        CylinderDesc &c = s.cylinders[i];
        c.ends = kinds[i % 6];
        if (i % 3 == 1) c.top_radius = i % 9 == 1 ? 0.0f : c.radius * (0.2f + 2 * u(rng));
        if (i % 11 == 0) c.top = c.base, c.ends = {End::round, End::round}, c.top_radius = -1;
    }
    return s;
}

}  // namespace cylcast::test
