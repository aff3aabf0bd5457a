#version 460
// The GPU side of cylcast. Each invocation is a lane that takes pixels of a chunk one
// after another (DispatchParams in src/kernel/layout.h) and runs each pixel's task of
// src/kernel/trace.h a pass at a time, until the chunk is used up or the budget of
// loop passes is; the task it is in the middle of then waits in its slot for the next
// dispatch (src/vulkan/vulkan_renderer.cpp dispatches until the chunk is done).
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#define real float
#include "kernel/bridge.h"
#include "kernel/layout.h"
// The figure's features the pipeline compiles in (layout.h: FEATURE_*): none in the
// plain build (CMakeLists.txt), else all of them unless the host specializes it for
// the scene.
#ifdef PLAIN_FIGURE
const uint FIGURE_FEATURES = 0u;
#else
layout(constant_id = 0) const uint FIGURE_FEATURES = ALL_FEATURES;
#endif
#define USES(feature) ((FIGURE_FEATURES & (feature)) != 0u)
#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/shapes.h"
#include "kernel/camera.h"
#include "kernel/shading.h"
#include "kernel/lighting.h"
#include "kernel/occlusion.h"

layout(local_size_x = WORKGROUP_SIZE) in;

// Storage buffers, not uniforms: vulkan_renderer.cpp says why.
layout(std430, binding = 0) readonly buffer Frame { FrameParams frame; };
// Cylinders, lights and nodes as texels of four uints (vulkan_renderer.cpp says why).
layout(binding = 1) uniform usamplerBuffer cylinder_texels;
layout(binding = 2) uniform usamplerBuffer light_texels;
layout(binding = 3) uniform usamplerBuffer node_texels;
layout(std430, binding = 4) buffer Slots { LaneSlot slots[]; };
layout(std430, binding = 5) buffer Pixels { PixelOut pixels[]; };
layout(std430, binding = 6) buffer Counters { LaneCounters counters; };
layout(std430, binding = 7) readonly buffer Dispatch { DispatchParams dispatch; };
// A scene's SegmentShapes, two texels each; one texel of nothing in a scene with none
// (one of cylinders and capsules: layout.h, CYLINDER_CAPSULE).
layout(binding = 8) uniform usamplerBuffer shape_texels;

#define SCENE_IN
#define SCENE_ARG
Cylinder load_cylinder(uint i) {
    uvec4 a = texelFetch(cylinder_texels, int(3u * i));
    uvec4 b = texelFetch(cylinder_texels, int(3u * i + 1u));
    uvec4 c = texelFetch(cylinder_texels, int(3u * i + 2u));
    Cylinder cylinder;
    cylinder.base = uintBitsToFloat(a.xyz);
    cylinder.radius = uintBitsToFloat(a.w);
    cylinder.axis = uintBitsToFloat(b.xyz);
    cylinder.height = uintBitsToFloat(b.w);
    cylinder.albedo = uintBitsToFloat(c.xyz);
    cylinder.flags = c.w;
    return cylinder;
}

Light load_light(uint i) {
    Light light;
    uvec4 a = texelFetch(light_texels, int(2u * i));
    light.to_light = uintBitsToFloat(a.xyz);
    light.kind = a.w;
    light.color = uintBitsToFloat(texelFetch(light_texels, int(2u * i + 1u)).xyz);
    light.pad1 = 0.0;
    return light;
}

BvhNode load_node(uint i) {
    uvec4 a = texelFetch(node_texels, int(2u * i));
    uvec4 b = texelFetch(node_texels, int(2u * i + 1u));
    BvhNode node;
    node.lo = uintBitsToFloat(a.xyz);
    node.first = a.w;
    node.hi = uintBitsToFloat(b.xyz);
    node.count = b.w;
    return node;
}

SegmentShape load_shape(uint i) {
    uvec4 a = texelFetch(shape_texels, int(2u * i));
    uvec4 b = texelFetch(shape_texels, int(2u * i + 1u));
    SegmentShape shape;
    shape.slope = uintBitsToFloat(a.x);
    shape.side_radius = uintBitsToFloat(a.y);
    shape.side_lo = uintBitsToFloat(a.z);
    shape.side_hi = uintBitsToFloat(a.w);
    shape.base_ball = uintBitsToFloat(b.x);
    shape.top_ball = uintBitsToFloat(b.y);
    shape.ends = b.z;
    shape.pad0 = 0u;
    return shape;
}

#define CYLINDER(i) load_cylinder(i)
#define SHAPE(i) load_shape(i)
#define HAS_SHAPES USES(FEATURE_SHAPES)
#define HAS_SHAPE_RECORDS USES(FEATURE_SHAPE_RECORDS)
#define LIGHT(i) load_light(i)
// The material table follows the lights in their buffer, four weights a texel.
real load_material(uint m) {
    return uintBitsToFloat(texelFetch(light_texels, int(2u * frame.light_count + m / 4u))[m % 4u]);
}
#define MATERIAL(m) load_material(m)
#define NODE(i) load_node(i)
// The walk keeps its stack in the lane's slot of the task buffer: nothing to copy
// when a task is stored or resumed, and as fast as a private array on lavapipe.
uint lane;
#define STACK(i) slots[lane].stack[i]
#define SUBGROUP_MAX(x) subgroupMax(x)
#include "kernel/hits.h"
#include "kernel/bvh.h"
uint walk_pass(Ray ray, uint cap, inout TaskState task) {
    return binary_walk_pass(ray, cap, task);
}
#include "kernel/trace.h"

void main() {
    lane = gl_GlobalInvocationID.x;
    uint pixel_index = slots[lane].pixel;
    TaskState task;
    PixelOut pixel;
    task.phase = PHASE_DONE;
    if (pixel_index != NO_PIXEL) {
        task = slots[lane].state;
        pixel = pixels[pixel_index];
    }
    uint budget = dispatch.step_budget;
    uint spent = 0u;
    while (spent < budget) {
        if (task.phase == PHASE_DONE) {
            // The pixel is done: out with it, and on to the chunk's next one.
            if (pixel_index != NO_PIXEL) {
                pixels[pixel_index] = pixel;
                atomicAdd(counters.completed, 1u);
            }
            pixel_index = atomicAdd(counters.next, 1u);
            if (pixel_index >= dispatch.chunk_pixels) {
                pixel_index = NO_PIXEL;
                break;
            }
            if (USES(FEATURE_RAYS) && frame.mode == MODE_RAYS) {
                // The host wrote the query where its answer goes.
                pixel = pixels[pixel_index];
                start_query(frame, pixel, task);
            } else {
                start_task(frame, task);
                pixel.color = vec3(0.0);
                pixel.depth = 0.0;
                pixel.normal = vec3(0.0);
                pixel.id = 0u;
                pixel.coverage = 0u;
                pixel.pad0 = 0u;
                pixel.pad1 = 0u;
                pixel.pad2 = 0u;
            }
        }
        uint band_pixel = dispatch.chunk_first + pixel_index;
        spent = run_pass(frame, band_pixel % frame.width, dispatch.first_row + band_pixel / frame.width, spent, budget,
                         task, pixel);
    }
    // The budget is spent: a finished pixel goes out, an unfinished task into the slot.
    if (pixel_index != NO_PIXEL) {
        pixels[pixel_index] = pixel;
        if (task.phase == PHASE_DONE) {
            atomicAdd(counters.completed, 1u);
            pixel_index = NO_PIXEL;
        } else {
            slots[lane].state = task;
            atomicAdd(counters.suspended, 1u);
        }
    }
    slots[lane].pixel = pixel_index;
}
