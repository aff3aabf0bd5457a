// One pixel's work, in stages that both backends run. The CPU, and the compute
// shader when the scene is small, run them back to back over the whole cylinder list
// (trace_pixel). For larger scenes the shader runs one stage per dispatch over a
// slice of the list: lavapipe silently cuts any invocation off after 65535 loop
// iterations. Both orders do the same arithmetic, so the results are the same bits.
// Kernel header, single precision only: it reads the device layout (layout.h).
//
// The scene's arrays are reached through CYLINDER(i) and LIGHT(i), and functions
// that need them take SCENE_IN / pass SCENE_ARG: globals in GLSL, a SceneData in C++.
#ifdef __cplusplus
#define SCENE_IN const SceneData &scene,
#define SCENE_ARG scene,
#define CYLINDER(i) scene.cylinders[i]
#define LIGHT(i) scene.lights[i]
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

INLINE Ray sample_ray(IN(FrameParams) frame, uint px, uint py, uint sample_index) {
    real x = real(0.5);
    real y = real(0.5);
    if (sample_index != SAMPLE_CENTRE) {
        sample_position(sample_index, frame.samples, x, y);
    }
    return camera_ray(frame.camera, px, py, x, y);
}

INLINE uint sample_count(IN(FrameParams) frame) {
    return frame.samples;
}

// The centre ray feeds the id, depth and normal images; with one sample per pixel
// that sample is the centre ray.
INLINE bool writes_aovs(IN(FrameParams) frame, uint sample_index) {
    return sample_index == SAMPLE_CENTRE || sample_count(frame) == 1u;
}

// The hit that STAGE_NEAREST found, with its normal, recomputed from the cylinder's
// id: the same function on the same inputs gives the same t.
INLINE Hit recorded_hit(SCENE_IN IN(Ray) ray, IN(TraceState) state) {
    Hit hit;
    intersect_cylinder(ray, shape_of(CYLINDER(state.hit_id - 1u)), real(0), UNBOUNDED, hit);
    return hit;
}

// Nearest hit over cylinders [first, last); ties keep the lower index.
INLINE void stage_nearest(SCENE_IN IN(Ray) ray, IN(DispatchParams) d, INOUT(TraceState) state) {
    if (d.first == 0u) {
        state.hit_id = 0u;
        state.t = UNBOUNDED;
        state.lit = vec3(real(0));
    }
    for (uint i = d.first; i < d.last; ++i) {
        Hit hit;
        if (intersect_cylinder(ray, shape_of(CYLINDER(i)), real(0), state.t, hit)) {
            state.t = hit.t;
            state.hit_id = i + 1u;
        }
    }
}

INLINE bool occluded_by_slice(SCENE_IN IN(Ray) shadow_ray, uint first, uint last, uint self) {
    for (uint i = first; i < last; ++i) {
        Hit hit;
        if (i != self && intersect_cylinder(shadow_ray, shape_of(CYLINDER(i)), real(0), UNBOUNDED, hit)) {
            return true;
        }
    }
    return false;
}

// Visibility of one light from the hit, over cylinders [first, last). The first
// slice decides what needs no other cylinder (facing away, blocked by itself), the
// last adds the light's contribution if nothing blocked it.
INLINE void shadow_test(SCENE_IN IN(FrameParams) frame, IN(Ray) ray, IN(Hit) hit, IN(DispatchParams) d, uint light_index,
                        INOUT(TraceState) state) {
    Light light = LIGHT(light_index);
    real cosine = lambert(facing_normal(hit.normal, ray.dir), light.to_light);
    uint self = state.hit_id - 1u;
    Ray shadow_ray;
    shadow_ray.origin = point_at(ray, hit.t);
    shadow_ray.dir = light.to_light;
    if (d.first == 0u) {
        bool self_blocked = frame.shadows != 0u && blocks_itself(shape_of(CYLINDER(self)), shadow_ray.origin,
                                                                  hit.normal, light.to_light);
        state.occluded = cosine == real(0) || self_blocked ? 1u : 0u;
    }
    if (state.occluded == 0u && frame.shadows != 0u && occluded_by_slice(SCENE_ARG shadow_ray, d.first, d.last, self)) {
        state.occluded = 1u;
    }
    if (d.last == frame.cylinder_count && state.occluded == 0u) {
        state.lit = state.lit + light.color * cosine;
    }
}

// Lights [first_light, last_light), in order. Several lights share a dispatch only
// when it covers the whole cylinder list (state.occluded holds one light's answer).
INLINE void stage_shadow(SCENE_IN IN(FrameParams) frame, IN(Ray) ray, IN(DispatchParams) d, INOUT(TraceState) state) {
    if (state.hit_id == 0u) {
        return;
    }
    Hit hit = recorded_hit(SCENE_ARG ray, state);
    for (uint l = d.first_light; l < d.last_light; ++l) {
        shadow_test(SCENE_ARG frame, ray, hit, d, l, state);
    }
}

// Shade the sample, add it to the pixel's colour, and write the AOVs from the centre ray.
INLINE void stage_resolve(SCENE_IN IN(FrameParams) frame, IN(Ray) ray, IN(DispatchParams) d, IN(TraceState) state,
                          INOUT(PixelOut) pixel) {
    bool hit_something = state.hit_id != 0u;
    Hit hit;
    hit.t = real(0);
    hit.normal = vec3(real(0));
    if (hit_something) {
        hit = recorded_hit(SCENE_ARG ray, state);
    }
    if (writes_aovs(frame, d.sample_index)) {
        pixel.id = state.hit_id;
        pixel.depth = hit_something ? hit.t : uintBitsToFloat(NO_HIT_DEPTH_BITS);
        pixel.normal = hit.normal;
    }
    if (d.sample_index == SAMPLE_CENTRE) {
        return;
    }
    vec3 color = hit_something ? shade(CYLINDER(state.hit_id - 1u).albedo, frame.ambient, state.lit) : frame.background;
    pixel.color = d.sample_index == 0u ? color : pixel.color + color;
    uint count = sample_count(frame);
    if (count > 1u && d.sample_index == count - 1u) {
        pixel.color = pixel.color / real(count);
    }
}

// One sample of a pixel, every stage over the whole cylinder list. The centre ray
// (when spp > 1) only feeds the AOVs and tests no light.
INLINE void trace_sample(SCENE_IN IN(FrameParams) frame, uint px, uint py, uint sample_index, INOUT(PixelOut) pixel) {
    DispatchParams d;
    d.first = 0u;
    d.last = frame.cylinder_count;
    d.sample_index = sample_index;
    d.first_light = 0u;
    d.last_light = sample_index == SAMPLE_CENTRE ? 0u : frame.light_count;
    Ray ray = sample_ray(frame, px, py, sample_index);
    TraceState state;
    stage_nearest(SCENE_ARG ray, d, state);
    stage_shadow(SCENE_ARG frame, ray, d, state);
    stage_resolve(SCENE_ARG frame, ray, d, state, pixel);
}

// Every sample of a pixel, in the order the dispatches follow: the colour samples,
// then (when there are several) the centre ray for the AOVs.
INLINE void trace_pixel(SCENE_IN IN(FrameParams) frame, uint px, uint py, INOUT(PixelOut) pixel) {
    uint count = sample_count(frame);
    uint passes = count > 1u ? count + 1u : count;
    for (uint s = 0u; s < passes; ++s) {
        trace_sample(SCENE_ARG frame, px, py, s < count ? s : SAMPLE_CENTRE, pixel);
    }
}

INLINE void run_stage(SCENE_IN IN(FrameParams) frame, IN(DispatchParams) d, uint px, uint py, INOUT(TraceState) state,
                      INOUT(PixelOut) pixel) {
    if (d.stage == STAGE_WHOLE_PIXEL) {
        trace_pixel(SCENE_ARG frame, px, py, pixel);
        return;
    }
    if (d.stage == STAGE_WHOLE_SAMPLE) {
        trace_sample(SCENE_ARG frame, px, py, d.sample_index, pixel);
        return;
    }
    Ray ray = sample_ray(frame, px, py, d.sample_index);
    if (d.stage == STAGE_NEAREST) {
        stage_nearest(SCENE_ARG ray, d, state);
    } else if (d.stage == STAGE_SHADOW) {
        stage_shadow(SCENE_ARG frame, ray, d, state);
    } else {
        stage_resolve(SCENE_ARG frame, ray, d, state, pixel);
    }
}
