#version 460
// The GPU side of cylcast: one invocation per pixel runs the pixel's task of
// src/kernel/trace.h for a budget of steps, and stores it if the budget runs out;
// the host (src/vulkan/vulkan_renderer.cpp) then dispatches again to resume it.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require

#define real float
#include "kernel/bridge.h"
#include "kernel/layout.h"
#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/camera.h"
#include "kernel/shading.h"

layout(local_size_x = WORKGROUP_WIDTH, local_size_y = WORKGROUP_HEIGHT) in;

// Storage buffers, not uniforms: vulkan_renderer.cpp says why.
layout(std430, binding = 0) readonly buffer Frame { FrameParams frame; };
// Cylinders, lights and nodes as texels of four uints (vulkan_renderer.cpp says why).
layout(binding = 1) uniform usamplerBuffer cylinder_texels;
layout(binding = 2) uniform usamplerBuffer light_texels;
layout(binding = 3) uniform usamplerBuffer node_texels;
layout(std430, binding = 4) buffer Tasks { PixelTask tasks[]; };
layout(std430, binding = 5) buffer Pixels { PixelOut pixels[]; };
layout(std430, binding = 6) buffer Suspended { uint suspended; };
layout(std430, binding = 7) readonly buffer Dispatch { DispatchParams dispatch; };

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
    light.to_light = uintBitsToFloat(texelFetch(light_texels, int(2u * i)).xyz);
    light.pad0 = 0.0;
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

#define CYLINDER(i) load_cylinder(i)
#define LIGHT(i) load_light(i)
#define NODE(i) load_node(i)
// The walk keeps its stack in the pixel's slot of the task buffer: nothing to copy
// when a task is stored or resumed, and as fast as a private array on lavapipe.
uint slot;
#define STACK(i) tasks[slot].stack[i]
#define SUBGROUP_MAX(x) subgroupMax(x)
#include "kernel/hits.h"
#include "kernel/bvh.h"
uint walk(Ray ray, RaySlabs slabs, uint spent, uint budget, inout TaskState task) {
    return binary_walk(ray, slabs, spent, budget, task);
}
#include "kernel/trace.h"

// The frame workgroup this invocation's workgroup stands for: the j-th of dispatch
// k is k + K * ((j * stride) mod J). Products stay below 2^32: J <= 512 (host).
uint frame_workgroup() {
    uint j = gl_WorkGroupID.x;
    uint shuffled = (j * dispatch.shuffle_stride) % dispatch.dispatch_workgroups;
    return dispatch.dispatch_index + dispatch.dispatch_count * shuffled;
}

void main() {
    uint workgroup = frame_workgroup();
    uint px = (workgroup % dispatch.workgroups_x) * WORKGROUP_WIDTH + gl_LocalInvocationID.x;
    uint row = (workgroup / dispatch.workgroups_x) * WORKGROUP_HEIGHT + gl_LocalInvocationID.y;
    if (workgroup >= dispatch.workgroup_count || px >= frame.width || row >= dispatch.rows) {
        return;
    }
    uint py = dispatch.first_row + row;
    slot = gl_WorkGroupID.x * (WORKGROUP_WIDTH * WORKGROUP_HEIGHT) + gl_LocalInvocationIndex;
    TaskState task;
    PixelOut pixel;
    if (dispatch.resume == 0u) {
        start_task(frame, task);
        pixel.color = vec3(0.0);
        pixel.depth = 0.0;
        pixel.normal = vec3(0.0);
        pixel.id = 0u;
    } else {
        task = tasks[slot].state;
        if (task.phase == PHASE_DONE) {
            return;
        }
        pixel = pixels[slot];
    }
    run_task(frame, px, py, dispatch.step_budget, task, pixel);
    pixels[slot] = pixel;
    // A finished pixel only needs its slot marked for the resuming dispatches: lavapipe
    // stores to a storage buffer one lane at a time, so the whole task costs 16 times more.
    if (task.phase == PHASE_DONE) {
        tasks[slot].state.phase = PHASE_DONE;
        return;
    }
    tasks[slot].state = task;
    atomicAdd(suspended, 1u);
}
