// One pixel's work as a task that both backends run step by step: the colour
// samples (then the centre ray for the AOVs when spp > 1), each a nearest-hit walk of
// the BVH followed by one shadow walk per light and one walk per ambient occlusion
// ray. lavapipe silently stops a shader's loops after 65535 passes (layout.h:
// MAX_STEP_BUDGET), so the shader runs a task for a budget of loop passes, stores it
// when the budget runs out and resumes it in the next dispatch; the CPU runs it to
// the end in one go. A task holds everything it needs to go on exactly, so where it
// was cut makes no difference to a single bit.
// Kernel header, single precision only: it reads the device layout (layout.h).
//
// The scene's arrays are reached through CYLINDER(i) and LIGHT(i), and functions that
// need them take SCENE_IN / pass SCENE_ARG: globals in GLSL, a SceneData and a
// TraversalStack in C++ (kernel.h). Each ray is walked by walk_pass(): a few leaves'
// worth of the binary walk of kernel/bvh.h in the shader; in C++, that or, where the
// scene has the wide layout, the CPU's whole walk of it (kernel/wide_walk.h).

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

// The normal at the pass's hit on the side the camera ray came from.
INLINE vec3 hit_facing(IN(Ray) camera, IN(TaskState) task) {
    return facing_normal(task.normal, camera.dir);
}

INLINE vec3 occlusion_ray_dir(IN(FrameParams) frame, uint px, uint py, IN(Ray) camera, IN(TaskState) task) {
    uint hash = pixel_hash(px, py, sample_of_pass(frame, task.pass));
    return occlusion_direction(hit_facing(camera, task), task.occlusion_ray, frame.occlusion_rays, hash);
}

// The ray the task walks: the pass's camera ray, or from its hit the direction that
// start_light or start_occlusion_ray chose, kept so that no pass works it out again
// (lavapipe would run that work in every pass, for every lane).
INLINE Ray walked_ray(IN(Ray) camera, IN(TaskState) task) {
    Ray ray = camera;
    if (task.phase != PHASE_NEAREST) {
        ray.origin = point_at(camera, task.hit_t);
        ray.dir = task.walk_dir;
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
    task.highlight = vec3(real(0));
    task.reach = UNBOUNDED;
    task.occlusion_ray = 0u;
    task.open_rays = 0u;
    begin_walk(frame, task);
}

INLINE void start_task(IN(FrameParams) frame, OUT(TaskState) task) {
    task.pass = 0u;
    task.covered = 0u;
    task.pad0 = 0u;
    task.walk_dir = vec3(real(0));
    task.pad1 = 0u;
    start_pass(frame, task);
}

// Aims the task at light task.light from the hit: the direction and distance to
// walk, and Lambert's cosine there (0 behind the surface).
INLINE real aim_light(SCENE_IN IN(Ray) camera, INOUT(TaskState) task) {
    real distance;
    vec3 to_light = towards_light(LIGHT(task.light), point_at(camera, task.hit_t), distance);
    task.phase = PHASE_SHADOW;
    task.reach = distance;
    task.walk_dir = to_light;
    end_walk(task);
    return lambert(hit_facing(camera, task), to_light);
}

// Light task.light seen from the hit. Its cosine is 0, and no walk is needed, when
// it lies behind the surface or the hit cylinder itself blocks it; a walk that meets
// another cylinder before the light sets it to 0 too (visit_leaf).
INLINE void start_light(SCENE_IN IN(FrameParams) frame, IN(Ray) camera, INOUT(TaskState) task) {
    real cosine = aim_light(SCENE_ARG camera, task);
    bool self_blocked = frame.shadows != 0u &&
                        hit_blocks_itself(SCENE_ARG task, point_at(camera, task.hit_t), task.walk_dir);
    task.cosine = self_blocked ? real(0) : cosine;
    if (task.cosine != real(0) && frame.shadows != 0u) {
        begin_walk(frame, task);
    }
}

// What a visible light adds, from the direction and distance start_light found:
// Lambert's term to `lit`, and the highlight of a cylinder whose material has a
// specular weight.
INLINE void add_light(SCENE_IN IN(FrameParams) frame, IN(Ray) camera, INOUT(TaskState) task) {
    vec3 arriving = arriving_light(LIGHT(task.light), task.reach);
    task.lit = task.lit + arriving * task.cosine;
    if (!USES(FEATURE_HIGHLIGHTS) || task.cosine == real(0)) {
        return;
    }
    real weight = MATERIAL((CYLINDER(task.hit - 1u).flags >> CYLINDER_MATERIAL_SHIFT) & CYLINDER_MATERIAL_MASK);
    if (weight != real(0)) {
        real highlight = weight * blinn_phong(hit_facing(camera, task), task.walk_dir, camera.dir, frame.shininess);
        task.highlight = task.highlight + arriving * highlight;
    }
}

// Aims the task at occlusion ray task.occlusion_ray from the hit.
INLINE void aim_occlusion_ray(IN(FrameParams) frame, uint px, uint py, IN(Ray) camera, INOUT(TaskState) task) {
    task.phase = PHASE_OCCLUSION;
    task.reach = frame.occlusion_reach;
    task.walk_dir = occlusion_ray_dir(frame, px, py, camera, task);
    end_walk(task);
}

// Occlusion ray task.occlusion_ray from the hit: open (cosine 1) until a cylinder
// within occlusion_reach blocks it; one that enters the hit cylinder itself is
// blocked at once, with no walk.
INLINE void start_occlusion_ray(SCENE_IN IN(FrameParams) frame, uint px, uint py, IN(Ray) camera,
                                INOUT(TaskState) task) {
    aim_occlusion_ray(frame, px, py, camera, task);
    bool self_blocked = hit_blocks_itself(SCENE_ARG task, point_at(camera, task.hit_t), task.walk_dir);
    task.cosine = self_blocked ? real(0) : real(1);
    if (!self_blocked) {
        begin_walk(frame, task);
    }
}

// The ambient light that reaches the hit: all of it, or the share of open occlusion rays.
INLINE real ambient_at(IN(FrameParams) frame, IN(TaskState) task) {
    if (!USES(FEATURE_OCCLUSION) || frame.occlusion_rays == 0u) {
        return frame.ambient;
    }
    return frame.ambient * (real(task.open_rays) / real(frame.occlusion_rays));
}

// A colour sample's colour: shaded and fogged where it hit, the background where not
// (nothing where the background is transparent: resolve_pass averages the hits alone).
INLINE vec3 sample_color(SCENE_IN IN(FrameParams) frame, IN(TaskState) task) {
    if (task.hit == 0u) {
        return frame.transparent != 0u ? vec3(real(0)) : frame.background;
    }
    vec3 albedo = CYLINDER(task.hit - 1u).albedo;
    return fogged(frame, shade(albedo, ambient_at(frame, task), task.lit) + task.highlight, task.hit_t);
}

// The samples' sum made their mean: over all samples, or over those that hit where the
// background is transparent (the colour is not premultiplied by coverage).
INLINE vec3 sample_mean(IN(FrameParams) frame, vec3 sum, uint covered) {
    uint count = frame.transparent != 0u ? covered : sample_count(frame);
    if (count <= 1u) {
        return sum;
    }
    return sum / real(count);
}

// The pass's sample (its colour, where it is a colour sample) added to the pixel, and
// the AOVs written from the centre ray.
INLINE void record_pass(IN(FrameParams) frame, vec3 color, INOUT(TaskState) task, INOUT(PixelOut) pixel) {
    uint sample_index = sample_of_pass(frame, task.pass);
    bool hit_something = task.hit != 0u;
    if (writes_aovs(frame, sample_index)) {
        pixel.id = hit_something ? task.hit_id + 1u : 0u;
        pixel.depth = hit_something ? task.hit_t : uintBitsToFloat(NO_HIT_DEPTH_BITS);
        pixel.normal = task.normal;
    }
    if (sample_index != SAMPLE_CENTRE) {
        pixel.color = sample_index == 0u ? color : pixel.color + color;
        task.covered = task.covered + (hit_something ? 1u : 0u);
        pixel.coverage = task.covered;
        if (sample_index == sample_count(frame) - 1u) {
            pixel.color = sample_mean(frame, pixel.color, task.covered);
        }
    }
}

// Shade the pass's sample, add it to the pixel, and go on to the next pass.
INLINE void resolve_pass(SCENE_IN IN(FrameParams) frame, INOUT(TaskState) task, INOUT(PixelOut) pixel) {
    vec3 color = vec3(real(0));
    if (sample_of_pass(frame, task.pass) != SAMPLE_CENTRE) {
        color = sample_color(SCENE_ARG frame, task);
    }
    record_pass(frame, color, task, pixel);
    task.pass = task.pass + 1u;
    if (task.pass == pass_count(frame)) {
        task.phase = PHASE_DONE;
        end_walk(task);
        return;
    }
    start_pass(frame, task);
}

// A walk is over: after the nearest hit, a light's shadow walk (whose cosine is 0 if
// something blocked it) or an occlusion ray's walk, start the next light's, then the
// next occlusion ray's, or resolve the pass.
INLINE void finish_walk(SCENE_IN IN(FrameParams) frame, uint px, uint py, IN(Ray) camera, INOUT(TaskState) task,
                        INOUT(PixelOut) pixel) {
    if (task.phase == PHASE_SHADOW) {
        add_light(SCENE_ARG frame, camera, task);
        task.light = task.light + 1u;
    }
    if (USES(FEATURE_OCCLUSION) && task.phase == PHASE_OCCLUSION) {
        task.open_rays = task.open_rays + (task.cosine != real(0) ? 1u : 0u);
        task.occlusion_ray = task.occlusion_ray + 1u;
    }
    bool lit_sample = task.hit != 0u && sample_of_pass(frame, task.pass) != SAMPLE_CENTRE;
    if (lit_sample && task.light < frame.light_count) {
        start_light(SCENE_ARG frame, camera, task);
    } else if (USES(FEATURE_OCCLUSION) && lit_sample && task.occlusion_ray < frame.occlusion_rays) {
        start_occlusion_ray(SCENE_ARG frame, px, py, camera, task);
    } else {
        resolve_pass(SCENE_ARG frame, task, pixel);
    }
}

// Ray queries (MODE_RAYS, FEATURE_RAYS): a ray the host made, held in its PixelOut
// and answered there, walked as a camera ray (QUERY_NEAREST) or as a shadow ray
// (QUERY_BLOCKED). The query: color the origin, normal the unit direction, depth
// the reach of a blocked query, id the reordered index + 1 of the cylinder it
// leaves (not tested; 0: none), coverage the kind.
INLINE Ray query_ray(IN(PixelOut) query) {
    Ray ray;
    ray.origin = query.color;
    ray.dir = query.normal;
    return ray;
}

INLINE void start_query(IN(FrameParams) frame, IN(PixelOut) query, OUT(TaskState) task) {
    start_task(frame, task);
    if (query.coverage == QUERY_BLOCKED) {
        task.phase = PHASE_SHADOW;
        task.reach = query.depth;
        task.hit = query.id;
        task.cosine = real(1);
    }
}

// The answer, in the query's place: for the nearest hit, id the scene-file index + 1
// (0: none), depth its t, normal its normal and coverage its reordered index + 1;
// for a blocked query, id 1 where something blocks the ray, else 0.
INLINE void answer_query(INOUT(TaskState) task, INOUT(PixelOut) answer) {
    if (task.phase == PHASE_NEAREST) {
        bool hit_something = task.hit != 0u;
        answer.id = hit_something ? task.hit_id + 1u : 0u;
        answer.depth = hit_something ? task.hit_t : uintBitsToFloat(NO_HIT_DEPTH_BITS);
        answer.normal = task.normal;
        answer.coverage = task.hit;
    } else {
        answer.id = task.cosine == real(0) ? 1u : 0u;
    }
    task.phase = PHASE_DONE;
}

// One pass of run_task's loop: a few leaves' worth of the walk of the task's current
// ray and, for a lane whose walk is over, the move to its next ray, without waiting
// for the other lanes' walks. Returns `spent` with the pass's loop passes added (layout.h).
INLINE uint run_pass(SCENE_IN IN(FrameParams) frame, uint px, uint py, uint spent, uint budget,
                     INOUT(TaskState) task, INOUT(PixelOut) pixel) {
    if (USES(FEATURE_RAYS) && frame.mode == MODE_RAYS) {
        spent = spent + walk_pass(SCENE_ARG query_ray(pixel), budget - spent, task) + WALK_PASS_OVERHEAD;
        if (task.node == NO_NODE) {
            answer_query(task, pixel);
        }
        return spent;
    }
    Ray camera = camera_ray_of_pass(frame, px, py, task.pass);
    Ray ray = walked_ray(camera, task);
    spent = spent + walk_pass(SCENE_ARG ray, budget - spent, task) + WALK_PASS_OVERHEAD;
    if (task.node == NO_NODE) {
        finish_walk(SCENE_ARG frame, px, py, camera, task, pixel);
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

// A whole query, start to end: the CPU backend.
INLINE void trace_query(SCENE_IN IN(FrameParams) frame, INOUT(PixelOut) query) {
    TaskState task;
    start_query(frame, query, task);
    while (task.phase != PHASE_DONE) {
        run_task(SCENE_ARG frame, 0u, 0u, 0xffffffffu, task, query);
    }
}

// A whole pixel, start to end: the CPU backend and the tests.
INLINE void trace_pixel(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(PixelOut) pixel) {
    TaskState task;
    start_task(frame, task);
    while (task.phase != PHASE_DONE) {
        run_task(SCENE_ARG frame, px, py, 0xffffffffu, task, pixel);
    }
}
