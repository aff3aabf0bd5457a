// The compute shader's workgroup: 64 lanes (DispatchParams), eight of lavapipe's 8-wide
// SIMD vectors.
#define WORKGROUP_SIZE 64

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
    uint flags;   // CYLINDER_CAPPED, its material (cylinder_material) and its index in the scene file (cylinder_index)
};
const uint CYLINDER_CAPPED = 1u;
// In a scene with other shapes (FEATURE_SHAPES), where every end is the shape's, the
// same bit marks a capsule: both ends balls of the cylinder's radius, whose pieces
// follow from the bounding cylinder alone (hits.h: capsule_parts), so that its
// SegmentShape is never read, and a scene of capsules (a tractogram's tubes) has none.
const uint CYLINDER_CAPSULE = 1u;
// Bits 1-7: the cylinder's entry in the material table (MATERIAL(m), kernel.h and
// render.comp), which holds each specular weight the scene uses; entry 0 is the scene's.
const uint CYLINDER_MATERIAL_SHIFT = 1u;
const uint CYLINDER_MATERIAL_MASK = 127u;
const uint MATERIAL_TABLE_SIZE = 128u;
// The BVH reorders the cylinders; the id image and ties between equal hits still
// follow the scene file's order, kept in the upper 24 bits (kMaxCylinders < 2^24).
const uint CYLINDER_INDEX_SHIFT = 8u;

// A shape beyond today's cylinder (kernel/shapes.h: ShapeParts, whose fields these are):
// a cone, round ends, a sphere. Only a scene that has one beside its capsules
// (CYLINDER_CAPSULE) holds these, one for each Cylinder in the same order; that
// Cylinder is then the shape's bounding cylinder, balls included, which the box and
// the bounding-sphere test need no more than.
struct SegmentShape {
    real slope;
    real side_radius;
    real side_lo;
    real side_hi;
    real base_ball;
    real top_ball;
    uint ends;
    uint pad0;
};

// A node of the bounding volume hierarchy (src/accel/bvh_builder.h), 32 bytes.
// A leaf (count > 0) holds cylinders [first, first + count) of the reordered array;
// an inner node's two children are nodes first and first + 1, so they are fetched
// together. Boxes are padded outwards (bvh_builder.cpp), so a box test never rejects
// a ray that the cylinder test in float would accept.
struct BvhNode {
    vec3 lo;
    uint first;
    vec3 hi;
    uint count;
};

// A node as the walk carries it (kernel/bvh.h: node_ref): an inner node's first
// child, or a leaf's first cylinder with the leaf bit and count - 1 above it. A walk
// that reaches a node from its parent knows what it is without fetching it.
const uint NODE_LEAF_BIT = 0x80000000u;
const uint NODE_COUNT_SHIFT = 29u;       // count - 1 in bits 29 and 30: leaves of 1 to 4
const uint NODE_FIRST_MASK = 0x1fffffffu;

// A light. A directional one's `to_light` points towards it (unit), the opposite of
// the scene file's direction of travel; a point light's is its position.
struct Light {
    vec3 to_light;
    uint kind;  // LIGHT_*
    vec3 color;
    real pad1;
};
const uint LIGHT_DIRECTIONAL = 0u;
const uint LIGHT_POINT = 1u;                 // no fall-off
const uint LIGHT_POINT_INVERSE_SQUARE = 2u;  // colour / distance^2

// The camera reduced to what a pixel needs: the ray through image position (x, y)
// (pixels, y down) starts at origin + x * origin_step_x + y * origin_step_y and has
// direction corner + x * step_x + y * step_y. A pinhole camera has zero origin steps
// (every ray starts at the eye), an orthographic one zero direction steps (every ray
// is parallel): one formula for both, so no pixel pays for a branch.
struct CameraRays {
    vec3 origin;
    real pad0;
    vec3 corner;
    real pad1;
    vec3 step_x;
    real pad2;
    vec3 step_y;
    real pad3;
    vec3 origin_step_x;
    real pad4;
    vec3 origin_step_y;
    real pad5;
};

// Everything that is the same for every dispatch of a frame (a storage buffer).
struct FrameParams {
    CameraRays camera;
    vec3 background;
    real ambient;
    uint width;
    uint height;
    uint cylinder_count;
    uint light_count;
    uint samples;     // colour samples per pixel (camera.h: sample_position)
    uint node_count;  // of the BVH; 0 when there are no cylinders
    uint shadows;     // 0 or 1
    uint root;        // the root as a node reference (NODE_LEAF_BIT); NO_NODE when there are no cylinders
    uint occlusion_rays;  // ambient occlusion rays per colour sample; 0: none
    real occlusion_reach; // how far a cylinder occludes
    uint shininess;       // the Blinn-Phong exponent, 1 to MAX_SHININESS
    uint transparent;     // 1: the background is transparent (PixelOut.coverage; colours not premultiplied)
    vec3 fog_color;
    real fog_start;       // distance from the eye where the fog begins
    real fog_scale;       // 1 / (end - start), at most FOG_MAX_SCALE; 0: no fog
    uint mode;            // MODE_*
    uint pad1;
    uint pad2;
};
// The kinds of a figure's work a scene may ask for. The shader has them as a
// specialization constant (render.comp: USES), so that its pipeline compiles in only
// those the scene uses: lavapipe runs the code of every branch for all lanes, taken or
// not. Leaving one out only removes code that the scene's values would never run.
const uint FEATURE_OCCLUSION = 1u;     // FrameParams.occlusion_rays > 0
const uint FEATURE_HIGHLIGHTS = 2u;    // a material with a specular weight above 0
const uint FEATURE_POINT_LIGHTS = 4u;  // a light that is not directional
const uint FEATURE_FOG = 8u;           // FrameParams.fog_scale > 0
const uint FEATURE_RAYS = 16u;         // FrameParams.mode is MODE_RAYS
const uint FEATURE_SHAPES = 32u;       // the scene has shapes: capsules, or cylinders with SegmentShapes
const uint FEATURE_SHAPE_RECORDS = 64u;  // and SegmentShapes: a shape or a cylinder beside its capsules
const uint ALL_FEATURES = 127u;

// What a "pixel" of a dispatch is (FrameParams.mode). MODE_IMAGE: a pixel of the
// image, its samples, lights and occlusion rays (trace.h). MODE_RAYS: one ray query
// of a batch that the host made and answers itself from (the scene split:
// src/split/), held in PixelOut's place and answered there (trace.h: ray queries).
const uint MODE_IMAGE = 0u;
const uint MODE_RAYS = 1u;
// A query's kind: the nearest hit, or whether anything blocks the ray within its reach.
const uint QUERY_NEAREST = 0u;
const uint QUERY_BLOCKED = 1u;

// Shininess is a whole number, so that the power is a fixed run of products (shading.h).
const uint MAX_SHININESS = 4096u;
const uint SHININESS_BITS = 13u;
const real FOG_MAX_SCALE = real(1.0e20);

// What one dispatch does (a storage buffer the host fills). The shader's invocations
// are lanes that each take pixels from a chunk of the band, one after another, from a
// shared counter (LaneCounters.next), until the chunk is used up or their budget is;
// a lane keeps the task it is in the middle of in its slot (LaneSlot) for the next
// dispatch. So no lane waits long for its neighbours in a SIMD vector: one whose pixel
// is done takes the next. The chunk is pixels [chunk_first, chunk_first + chunk_pixels)
// of the band that starts at image row first_row, row-major; its outputs go to
// PixelOut i - chunk_first.
struct DispatchParams {
    uint first_row;     // of the image
    uint chunk_first;   // of the band
    uint chunk_pixels;
    uint step_budget;   // loop passes each SIMD vector may take, at most MAX_STEP_BUDGET
};

// What the lanes share, reset by the host for each chunk (next, completed) and each
// dispatch (suspended). Before each dispatch the host also pulls `next` back to
// chunk_pixels, which every lane that finds no pixel still adds itself to.
struct LaneCounters {
    uint next;       // the chunk's next pixel to take
    uint completed;  // pixels finished
    uint suspended;  // lanes that stored a task in this dispatch
    uint pad0;
};

// NO_PIXEL in LaneSlot.pixel: the lane holds no task.
const uint NO_PIXEL = 0xffffffffu;

// lavapipe silently stops a shader's loops after 65535 passes. The count is kept per
// SIMD vector (8 invocations with 256-bit vectors, 16 with 512), every loop's passes
// together, exit tests included, and a loop passes as long as any lane needs it. The
// step budget is therefore counted in those passes, for the vector as a whole: after
// the descent each lane adds the most passes any lane of its subgroup (the vector, on
// lavapipe) needed, so all lanes agree on what was spent and stop together (trace.h:
// run_task). A task stops once it has spent the budget, its last pass overrunning it
// by at most WALK_PASS_OVERHEAD (30, bvh.h) and the loop's exit by one more; the
// shader's main() runs that task loop and no other. So a budget of at most 64512
// keeps every vector under the limit.
const uint MAX_STEP_BUDGET = 64512u;

// Where a pixel's work stands (TaskState.phase).
const uint PHASE_NEAREST = 0u;  // nearest hit of the current sample's camera ray
const uint PHASE_SHADOW = 1u;   // is the hit point occluded from the current light
const uint PHASE_DONE = 2u;
const uint PHASE_OCCLUSION = 3u;  // is the current ambient occlusion ray blocked within occlusion_reach
const uint SAMPLE_CENTRE = 0xffffffffu;  // the pixel-centre ray that feeds the AOVs when spp > 1
const uint NO_HIT_DEPTH_BITS = 0x7f800000u;  // +infinity, the depth of the background, set as bits
const uint NO_NODE = 0xffffffffu;

// The builder keeps every leaf within this depth, so an ordered traversal, which
// stacks at most one node per level, never needs more entries.
const uint BVH_MAX_DEPTH = 30u;
const uint BVH_STACK_SIZE = 30u;

// One pixel's work in progress: with the traversal stack (LaneSlot), everything
// needed to resume it exactly. The kernel reaches the stack apart from the rest
// (STACK in trace.h): a struct holding arrays that are indexed at
// run time would be copied whole into and out of every function.
struct TaskState {
    uint phase;    // PHASE_*
    uint pass;     // colour samples 0 .. spp-1, then the centre ray when spp > 1
    uint light;    // PHASE_SHADOW: the light being tested
    uint hit;      // reordered index + 1 of the nearest hit so far; 0: none
    vec3 lit;      // sum over visible lights of max(0, N.L) * light colour
    real hit_t;    // t of that hit (UNBOUNDED when none)
    uint node;     // next node to visit, as a node reference; NO_NODE when the walk is over
    uint depth;    // entries on the stack
    uint hit_id;   // scene-file index of that hit (ties go to the lower)
    real node_entry;  // the ray's entry t into `node`
    vec3 normal;   // outward normal at the nearest hit
    real cosine;   // PHASE_SHADOW: the light's max(0, N.L) at the hit, 0 once something blocks it;
                   // PHASE_OCCLUSION: 1 while the ray is open, 0 once something blocks it
    vec3 highlight;   // sum over visible lights of the specular term * light colour
    real reach;       // PHASE_SHADOW and PHASE_OCCLUSION: how far a cylinder blocks the ray
    uint occlusion_ray;  // PHASE_OCCLUSION: the ray being walked
    uint open_rays;      // the sample's occlusion rays that nothing blocked
    uint covered;        // colour samples that hit a cylinder
    uint pad0;
    vec3 walk_dir;       // PHASE_SHADOW and PHASE_OCCLUSION: the walked ray's direction, from the hit
    uint pad1;
};

// A lane's slot in the task buffer: the task it stopped in the middle of, for the
// next dispatch to go on with. The shader walks with the stack in place.
struct LaneSlot {
    TaskState state;
    uint pixel;  // of the chunk; NO_PIXEL: no task
    uint pad0;
    uint pad1;
    uint pad2;
    // Nodes still to visit, the nearest on top: a node reference and the bits of the
    // ray's entry t into it, together, so that lavapipe pushes and pops each with one
    // loop over its lanes rather than two.
    uvec2 stack[BVH_STACK_SIZE];
};

// The finished pixel; the host converts it to the output images.
struct PixelOut {
    vec3 color;   // linear RGB, averaged over the colour samples
    real depth;   // t of the centre ray (ray directions are unit): distance from the eye
    vec3 normal;  // outward unit normal of the surface hit by the centre ray
    uint id;      // cylinder index + 1 hit by the centre ray; 0: background
    uint coverage;  // colour samples that hit a cylinder (the alpha of a transparent background)
    uint pad0;
    uint pad1;
    uint pad2;
};

#ifdef __cplusplus
static_assert(sizeof(Cylinder) == 48 && offsetof(Cylinder, radius) == 12 && offsetof(Cylinder, axis) == 16 &&
              offsetof(Cylinder, height) == 28 && offsetof(Cylinder, albedo) == 32 && offsetof(Cylinder, flags) == 44);
static_assert(sizeof(SegmentShape) == 32 && offsetof(SegmentShape, base_ball) == 16 &&
              offsetof(SegmentShape, ends) == 24);
static_assert(sizeof(Light) == 32 && offsetof(Light, color) == 16);
static_assert(sizeof(CameraRays) == 96 && offsetof(CameraRays, corner) == 16 && offsetof(CameraRays, step_x) == 32 &&
              offsetof(CameraRays, step_y) == 48 && offsetof(CameraRays, origin_step_x) == 64 &&
              offsetof(CameraRays, origin_step_y) == 80);
static_assert(sizeof(FrameParams) == 192 && offsetof(FrameParams, background) == 96 &&
              offsetof(FrameParams, ambient) == 108 && offsetof(FrameParams, width) == 112 &&
              offsetof(FrameParams, shadows) == 136 && offsetof(FrameParams, root) == 140 &&
              offsetof(FrameParams, occlusion_rays) == 144 && offsetof(FrameParams, transparent) == 156 &&
              offsetof(FrameParams, fog_color) == 160 && offsetof(FrameParams, fog_start) == 172 &&
              offsetof(FrameParams, fog_scale) == 176 && offsetof(FrameParams, mode) == 180);
static_assert(sizeof(BvhNode) == 32 && offsetof(BvhNode, first) == 12 && offsetof(BvhNode, hi) == 16 &&
              offsetof(BvhNode, count) == 28);
static_assert(sizeof(DispatchParams) == 16 && offsetof(DispatchParams, step_budget) == 12);
static_assert(sizeof(LaneCounters) == 16 && offsetof(LaneCounters, suspended) == 8);
static_assert(sizeof(TaskState) == 112 && offsetof(TaskState, lit) == 16 && offsetof(TaskState, hit_t) == 28 &&
              offsetof(TaskState, node) == 32 && offsetof(TaskState, hit_id) == 40 &&
              offsetof(TaskState, normal) == 48 && offsetof(TaskState, cosine) == 60 &&
              offsetof(TaskState, highlight) == 64 && offsetof(TaskState, reach) == 76 &&
              offsetof(TaskState, occlusion_ray) == 80 && offsetof(TaskState, covered) == 88 &&
              offsetof(TaskState, walk_dir) == 96);
static_assert(sizeof(LaneSlot) == 128 + 8 * BVH_STACK_SIZE && offsetof(LaneSlot, pixel) == 112 &&
              offsetof(LaneSlot, stack) == 128);
static_assert(sizeof(PixelOut) == 48 && offsetof(PixelOut, depth) == 12 && offsetof(PixelOut, normal) == 16 &&
              offsetof(PixelOut, id) == 28 && offsetof(PixelOut, coverage) == 32);
#endif
