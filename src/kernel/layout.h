// The compute shader's workgroup, one invocation per pixel. 8x8 measured as fast as
// 16x16, 32x2 and 64x1 on lavapipe (bench/bench.cpp, N = 256 at 960x540).
#define WORKGROUP_WIDTH 8
#define WORKGROUP_HEIGHT 8

// Host-device structs: the exact bytes the CPU writes into Vulkan buffers and the
// compute shader reads. std430 rules: a vec3 aligns to 16 bytes, so each vec3 is
// followed by a 4-byte scalar that fills the gap; the static_asserts pin it down.
// Included in C++ only inside namespace cylcast::kernel (single precision).

// A capped (or open) cylinder, with its axis already reduced on the host, in double
// precision, to a unit vector and a height: both backends then start from the same floats.
struct Cylinder {
    vec3 base;    // centre of the bottom cap, C_B in the note
    real radius;
    vec3 axis;    // unit axis from bottom to top, n in the note
    real height;  // |top - base|
    vec3 albedo;  // linear RGB
    uint flags;   // CYLINDER_CAPPED
};
const uint CYLINDER_CAPPED = 1u;

// A directional light. `to_light` points towards the light (unit), the opposite of
// the scene file's direction of travel.
struct Light {
    vec3 to_light;
    real pad0;
    vec3 color;
    real pad1;
};

// Pinhole camera reduced to what a pixel needs: the ray through image position
// (x, y) (pixels, y down) has direction corner + x * step_x + y * step_y.
struct CameraRays {
    vec3 eye;
    real pad0;
    vec3 corner;
    real pad1;
    vec3 step_x;
    real pad2;
    vec3 step_y;
    real pad3;
};

// Everything that is the same for every dispatch of a frame (a uniform buffer).
struct FrameParams {
    CameraRays camera;
    vec3 background;
    real ambient;
    uint width;
    uint height;
    uint cylinder_count;
    uint light_count;
    uint samples;     // colour samples per pixel (camera.h: sample_position)
    uint pad1;
    uint shadows;     // 0 or 1
    uint pad0;
};

// What one dispatch does (push constants): which pixels, which sample, which
// stage of the trace and which slice of the cylinder list.
struct DispatchParams {
    uint tile_x;
    uint tile_y;
    uint tile_width;
    uint tile_height;
    uint stage;        // STAGE_*
    uint sample_index; // SAMPLE_CENTRE, or a colour sample 0 .. samples-1
    uint first;        // cylinders [first, last) are tested by this dispatch
    uint last;
    uint first_light;  // lights [first_light, last_light) are tested by a STAGE_SHADOW dispatch
    uint last_light;
    uint workgroups_x; // of this dispatch, for the workgroup shuffle
    uint workgroups_y;
    uint shuffle_stride; // coprime to workgroups_x * workgroups_y
};
const uint STAGE_NEAREST = 0u;  // nearest hit of the sample's camera ray
const uint STAGE_SHADOW = 1u;   // is the hit point occluded from some lights
const uint STAGE_RESOLVE = 2u;  // shade the sample, accumulate, write the AOVs
const uint STAGE_WHOLE_PIXEL = 3u;   // every stage of every sample over all cylinders: trace_pixel()
const uint STAGE_WHOLE_SAMPLE = 4u;  // every stage of one sample over all cylinders: trace_sample()
const uint SAMPLE_CENTRE = 0xffffffffu;  // the pixel-centre ray that feeds the AOVs when spp > 1
const uint NO_HIT_DEPTH_BITS = 0x7f800000u;  // +infinity, the depth of the background, set as bits

// Per-pixel state carried from one stage to the next within a tile.
struct TraceState {
    real t;          // nearest hit so far (valid when hit_id != 0)
    uint hit_id;     // cylinder index + 1; 0: no hit yet
    uint occluded;   // the light being tested is blocked
    uint pad0;
    vec3 lit;        // sum over visible lights of max(0, N.L) * light colour
    real pad1;
};

// The finished pixel; the host converts it to the output images.
struct PixelOut {
    vec3 color;   // linear RGB, averaged over the colour samples
    real depth;   // t of the centre ray (ray directions are unit): distance from the eye
    vec3 normal;  // outward unit normal of the surface hit by the centre ray
    uint id;      // cylinder index + 1 hit by the centre ray; 0: background
};

#ifdef __cplusplus
static_assert(sizeof(Cylinder) == 48 && offsetof(Cylinder, radius) == 12 && offsetof(Cylinder, axis) == 16 &&
              offsetof(Cylinder, height) == 28 && offsetof(Cylinder, albedo) == 32 && offsetof(Cylinder, flags) == 44);
static_assert(sizeof(Light) == 32 && offsetof(Light, color) == 16);
static_assert(sizeof(CameraRays) == 64 && offsetof(CameraRays, corner) == 16 && offsetof(CameraRays, step_x) == 32 &&
              offsetof(CameraRays, step_y) == 48);
static_assert(sizeof(FrameParams) == 112 && offsetof(FrameParams, background) == 64 &&
              offsetof(FrameParams, ambient) == 76 && offsetof(FrameParams, width) == 80 &&
              offsetof(FrameParams, shadows) == 104);
static_assert(sizeof(DispatchParams) == 52 && offsetof(DispatchParams, first_light) == 32 &&
              offsetof(DispatchParams, shuffle_stride) == 48);
static_assert(sizeof(TraceState) == 32 && offsetof(TraceState, lit) == 16);
static_assert(sizeof(PixelOut) == 32 && offsetof(PixelOut, depth) == 12 && offsetof(PixelOut, normal) == 16 &&
              offsetof(PixelOut, id) == 28);
#endif
