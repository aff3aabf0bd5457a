// One pixel's work as a task that both backends run step by step: the colour
// samples (then the centre ray for the AOVs when spp > 1), each a nearest-hit walk of
// the BVH followed by one shadow walk per light. lavapipe silently stops a shader's
// loops after 65535 passes (layout.h: MAX_STEP_BUDGET), so the shader runs a task for
// a budget of loop passes, stores it when the budget runs out and resumes it in the
// next dispatch; the CPU runs it to the end in one go. A task holds everything it
// needs to go on exactly, so where it was cut makes no difference to a single bit.
// Kernel header, single precision only: it reads the device layout (layout.h).
//
// The scene's arrays are reached through CYLINDER(i) and LIGHT(i), and functions that
// need them take SCENE_IN / pass SCENE_ARG: globals in GLSL, a SceneData and a
// TraversalStack in C++ (kernel.h). Each ray is walked by walk_pass(): a leaf's worth
// of the binary walk of kernel/bvh.h in the shader; in C++, that or, where the scene
// has the wide layout, the CPU's whole walk of it (kernel/wide_walk.h).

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

// The ray the task walks: the pass's camera ray, or in PHASE_SHADOW the ray from its
// hit towards the current light.
INLINE Ray walked_ray(SCENE_IN IN(Ray) camera, IN(TaskState) task) {
    Ray ray = camera;
    if (task.phase == PHASE_SHADOW) {
        ray.origin = point_at(camera, task.hit_t);
        ray.dir = LIGHT(task.light).to_light;
    }
    return ray;
}

INLINE void start_pass(IN(FrameParams) frame, INOUT(TaskState) task) {
    task.phase = PHASE_NEAREST;
    task.light = 0u;
    task.hit = 0u;
    task.hit_t = UNBOUNDED;
    task.hit_id = 0u;
    task.lit = vec3(real(0));
    task.normal = vec3(real(0));
    task.cosine = real(0);
    begin_walk(frame, task);
}

INLINE void start_task(IN(FrameParams) frame, OUT(TaskState) task) {
    task.pass = 0u;
    start_pass(frame, task);
}

// Light task.light seen from the hit. Its cosine is 0, and no walk is needed, when
// it lies behind the surface or the hit cylinder itself blocks it; a walk that meets
// another cylinder sets it to 0 too (visit_leaf).
INLINE void start_light(SCENE_IN IN(FrameParams) frame, IN(Ray) camera, INOUT(TaskState) task) {
    vec3 to_light = LIGHT(task.light).to_light;
    task.phase = PHASE_SHADOW;
    real cosine = lambert(facing_normal(task.normal, camera.dir), to_light);
    bool self_blocked = frame.shadows != 0u && blocks_itself(shape_of(CYLINDER(task.hit - 1u)),
                                                              point_at(camera, task.hit_t), task.normal, to_light);
    task.cosine = self_blocked ? real(0) : cosine;
    end_walk(task);
    if (task.cosine != real(0) && frame.shadows != 0u) {
        begin_walk(frame, task);
    }
}

// Shade the pass's sample, add it to the pixel's colour, write the AOVs from the
// centre ray, and go on to the next pass.
INLINE void resolve_pass(SCENE_IN IN(FrameParams) frame, INOUT(TaskState) task, INOUT(PixelOut) pixel) {
    uint sample_index = sample_of_pass(frame, task.pass);
    bool hit_something = task.hit != 0u;
    vec3 albedo = vec3(real(0));
    if (hit_something) {
        albedo = CYLINDER(task.hit - 1u).albedo;
    }
    if (writes_aovs(frame, sample_index)) {
        pixel.id = hit_something ? task.hit_id + 1u : 0u;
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
        end_walk(task);
        return;
    }
    start_pass(frame, task);
}

// A walk is over: after the nearest hit, or after a light's shadow walk (whose
// cosine is 0 if something blocked it), test the next light or resolve the pass.
INLINE void finish_walk(SCENE_IN IN(FrameParams) frame, IN(Ray) camera, INOUT(TaskState) task,
                        INOUT(PixelOut) pixel) {
    if (task.phase == PHASE_SHADOW) {
        task.lit = task.lit + LIGHT(task.light).color * task.cosine;
        task.light = task.light + 1u;
    }
    bool lit_sample = task.hit != 0u && sample_of_pass(frame, task.pass) != SAMPLE_CENTRE;
    if (lit_sample && task.light < frame.light_count) {
        start_light(SCENE_ARG frame, camera, task);
    } else {
        resolve_pass(SCENE_ARG frame, task, pixel);
    }
}

// One pass of run_task's loop: a leaf's worth of the walk of the task's current ray
// and, for a lane whose walk is over, the move to its next ray, without waiting for
// the other lanes' walks. Returns `spent` with the pass's loop passes added (layout.h).
INLINE uint run_pass(SCENE_IN IN(FrameParams) frame, uint px, uint py, uint spent, uint budget,
                     INOUT(TaskState) task, INOUT(PixelOut) pixel) {
    Ray camera = camera_ray_of_pass(frame, px, py, task.pass);
    Ray ray = walked_ray(SCENE_ARG camera, task);
    uint steps = 0u;
    if (task.node != NO_NODE) {
        steps = walk_pass(SCENE_ARG ray, budget - spent, task);
    }
    spent = spent + SUBGROUP_MAX(steps) + WALK_PASS_OVERHEAD;
    if (task.node == NO_NODE) {
        finish_walk(SCENE_ARG frame, camera, task, pixel);
    }
    return spent;
}

// Runs the task until it is done or about `budget` loop passes are spent; returns
// what it spent.
INLINE uint run_task(SCENE_IN IN(FrameParams) frame, uint px, uint py, uint budget, INOUT(TaskState) task,
                     INOUT(PixelOut) pixel) {
    uint spent = 0u;
    while (task.phase != PHASE_DONE && spent < budget) {
        spent = run_pass(SCENE_ARG frame, px, py, spent, budget, task, pixel);
    }
    return spent;
}

// A whole pixel, start to end: the CPU backend and the tests.
INLINE void trace_pixel(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(PixelOut) pixel) {
    TaskState task;
    start_task(frame, task);
    while (task.phase != PHASE_DONE) {
        run_task(SCENE_ARG frame, px, py, 0xffffffffu, task, pixel);
    }
}
