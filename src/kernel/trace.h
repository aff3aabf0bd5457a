// One pixel's work as a task that both backends run step by step: the colour
// samples (then the centre ray for the AOVs when spp > 1), each a nearest-hit walk of
// the BVH followed by one shadow walk per light. lavapipe silently stops a shader's
// loops after 65535 passes (layout.h: MAX_STEP_BUDGET), so the shader runs a task for a budget of steps,
// stores it when the budget runs out and resumes it in the next dispatch; the CPU
// runs it to the end in one go. A task holds everything it needs to go on exactly,
// so where it was cut makes no difference to a single bit.
// Kernel header, single precision only: it reads the device layout (layout.h).
//
// The scene's arrays are reached through CYLINDER(i), LIGHT(i) and NODE(i), the
// traversal stack through STACK_NODE(i) and STACK_ENTRY(i), and functions that need
// them take SCENE_IN / pass SCENE_ARG: globals in GLSL, a SceneData and a
// TraversalStack in C++.
#ifdef __cplusplus
#define SCENE_IN [[maybe_unused]] const SceneData &scene, [[maybe_unused]] TraversalStack &stack,
#define SCENE_ARG scene, stack,
#define CYLINDER(i) scene.cylinders[i]
#define LIGHT(i) scene.lights[i]
#define NODE(i) scene.nodes[i]
#define STACK_NODE(i) stack.node[i]
#define STACK_ENTRY(i) stack.entry[i]
#endif

INLINE CylinderShape shape_of(IN(Cylinder) c) {
    CylinderShape s;
    s.base = c.base;
    s.axis = c.axis;
    s.height = c.height;
    s.radius = c.radius;
    s.capped = (c.flags & CYLINDER_CAPPED) != 0u;
    return s;
}

#include "kernel/bvh.h"

INLINE uint sample_count(IN(FrameParams) frame) {
    return frame.samples;
}

// The colour samples, and the centre ray when there are several.
INLINE uint pass_count(IN(FrameParams) frame) {
    uint count = sample_count(frame);
    return count > 1u ? count + 1u : count;
}

INLINE uint sample_of_pass(IN(FrameParams) frame, uint pass) {
    return pass < sample_count(frame) ? pass : SAMPLE_CENTRE;
}

INLINE Ray sample_ray(IN(FrameParams) frame, uint px, uint py, uint sample_index) {
    real x = real(0.5);
    real y = real(0.5);
    if (sample_index != SAMPLE_CENTRE) {
        sample_position(sample_index, frame.samples, x, y);
    }
    return camera_ray(frame.camera, px, py, x, y);
}

// The centre ray feeds the id, depth and normal images; with one sample per pixel
// that sample is the centre ray.
INLINE bool writes_aovs(IN(FrameParams) frame, uint sample_index) {
    return sample_index == SAMPLE_CENTRE || sample_count(frame) == 1u;
}

INLINE Ray camera_ray_of_pass(IN(FrameParams) frame, uint px, uint py, uint pass) {
    return sample_ray(frame, px, py, sample_of_pass(frame, pass));
}

// The ray the task is walking: the pass's camera ray, or in PHASE_SHADOW the ray
// from its hit towards the current light.
INLINE Ray task_ray(SCENE_IN IN(FrameParams) frame, uint px, uint py, IN(TaskState) task) {
    Ray ray = camera_ray_of_pass(frame, px, py, task.pass);
    if (task.phase == PHASE_SHADOW) {
        ray.origin = point_at(ray, task.hit_t);
        ray.dir = LIGHT(task.light).to_light;
    }
    return ray;
}

INLINE void start_pass(SCENE_IN IN(FrameParams) frame, IN(Ray) ray, INOUT(TaskState) task) {
    task.phase = PHASE_NEAREST;
    task.hit = 0u;
    task.hit_t = UNBOUNDED;
    task.lit = vec3(real(0));
    task.normal = vec3(real(0));
    task.blocked = 0u;
    task.cosine = real(0);
    begin_traversal(SCENE_ARG frame, ray_slabs(ray), UNBOUNDED, task);
}

INLINE void start_task(SCENE_IN IN(FrameParams) frame, uint px, uint py, OUT(TaskState) task) {
    task.pass = 0u;
    task.light = 0u;
    task.phase = PHASE_NEAREST;
    start_pass(SCENE_ARG frame, camera_ray_of_pass(frame, px, py, 0u), task);
}

// Light task.light seen from the hit: facing away or blocked by the hit cylinder
// itself needs no walk (task.blocked is then set and the walk is empty).
INLINE void start_light(SCENE_IN IN(FrameParams) frame, IN(Ray) camera, INOUT(TaskState) task) {
    Light light = LIGHT(task.light);
    task.phase = PHASE_SHADOW;
    task.cosine = lambert(facing_normal(task.normal, camera.dir), light.to_light);
    vec3 origin = point_at(camera, task.hit_t);
    bool self_blocked = frame.shadows != 0u && blocks_itself(shape_of(CYLINDER(task.hit - 1u)), origin,
                                                              task.normal, light.to_light);
    task.blocked = task.cosine == real(0) || self_blocked ? 1u : 0u;
    end_traversal(task);
    if (task.blocked == 0u && frame.shadows != 0u) {
        Ray shadow_ray;
        shadow_ray.origin = origin;
        shadow_ray.dir = light.to_light;
        begin_traversal(SCENE_ARG frame, ray_slabs(shadow_ray), UNBOUNDED, task);
    }
}

// Shade the pass's sample, add it to the pixel's colour, write the AOVs from the
// centre ray, and go on to the next pass.
INLINE void resolve_pass(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(TaskState) task,
                         INOUT(PixelOut) pixel) {
    uint sample_index = sample_of_pass(frame, task.pass);
    bool hit_something = task.hit != 0u;
    vec3 albedo = vec3(real(0));
    uint id = 0u;
    if (hit_something) {
        Cylinder c = CYLINDER(task.hit - 1u);
        albedo = c.albedo;
        id = cylinder_index(c) + 1u;
    }
    if (writes_aovs(frame, sample_index)) {
        pixel.id = id;
        pixel.depth = hit_something ? task.hit_t : uintBitsToFloat(NO_HIT_DEPTH_BITS);
        pixel.normal = task.normal;
    }
    if (sample_index != SAMPLE_CENTRE) {
        vec3 color = hit_something ? shade(albedo, frame.ambient, task.lit) : frame.background;
        pixel.color = sample_index == 0u ? color : pixel.color + color;
        uint count = sample_count(frame);
        if (count > 1u && sample_index == count - 1u) {
            pixel.color = pixel.color / real(count);
        }
    }
    task.pass = task.pass + 1u;
    if (task.pass == pass_count(frame)) {
        task.phase = PHASE_DONE;
        return;
    }
    start_pass(SCENE_ARG frame, camera_ray_of_pass(frame, px, py, task.pass), task);
}

// The nearest hit is known: record its normal and test the first light, or resolve.
INLINE void finish_nearest(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(TaskState) task,
                           INOUT(PixelOut) pixel) {
    Ray camera = camera_ray_of_pass(frame, px, py, task.pass);
    if (task.hit != 0u) {
        Hit hit;
        intersect_cylinder(camera, shape_of(CYLINDER(task.hit - 1u)), real(0), UNBOUNDED, hit);
        task.normal = hit.normal;
    }
    bool lights = task.hit != 0u && sample_of_pass(frame, task.pass) != SAMPLE_CENTRE && frame.light_count > 0u;
    if (!lights) {
        resolve_pass(SCENE_ARG frame, px, py, task, pixel);
        return;
    }
    task.light = 0u;
    start_light(SCENE_ARG frame, camera, task);
}

// The current light's walk is over: add its light if nothing blocked it, then the next.
INLINE void finish_shadow(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(TaskState) task,
                          INOUT(PixelOut) pixel) {
    if (task.blocked == 0u) {
        task.lit = task.lit + LIGHT(task.light).color * task.cosine;
    }
    task.light = task.light + 1u;
    if (task.light == frame.light_count) {
        resolve_pass(SCENE_ARG frame, px, py, task, pixel);
        return;
    }
    start_light(SCENE_ARG frame, camera_ray_of_pass(frame, px, py, task.pass), task);
}

// Runs the task for about `budget` steps (a leaf counts its cylinders and may
// overrun it by a few); returns what it spent. The ray is kept across steps and rebuilt
// only when the task moves on to another.
INLINE uint run_task(SCENE_IN IN(FrameParams) frame, uint px, uint py, uint budget, INOUT(TaskState) task,
                     INOUT(PixelOut) pixel) {
    Ray ray = task_ray(SCENE_ARG frame, px, py, task);
    RaySlabs slabs = ray_slabs(ray);
    uint spent = 0u;
    while (task.phase != PHASE_DONE && spent < budget) {
        if (task.node != NO_NODE) {
            BvhNode leaf;
            spent = spent + descend(SCENE_ARG slabs, budget - spent, task, leaf);
            if (leaf.count != 0u) {
                spent = spent + visit_leaf(SCENE_ARG ray, leaf, task);
            }
            continue;
        }
        if (task.phase == PHASE_NEAREST) {
            finish_nearest(SCENE_ARG frame, px, py, task, pixel);
        } else {
            finish_shadow(SCENE_ARG frame, px, py, task, pixel);
        }
        ray = task_ray(SCENE_ARG frame, px, py, task);
        slabs = ray_slabs(ray);
        spent = spent + 1u;
    }
    return spent;
}

// A whole pixel, start to end: the CPU backend and the tests.
INLINE void trace_pixel(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(PixelOut) pixel) {
    TaskState task;
    start_task(SCENE_ARG frame, px, py, task);
    while (task.phase != PHASE_DONE) {
        run_task(SCENE_ARG frame, px, py, 0xffffffffu, task, pixel);
    }
}
