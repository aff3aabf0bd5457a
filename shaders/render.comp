#version 460
// The GPU side of cylcast: one invocation per pixel of a tile runs the whole pixel
// (small scenes) or one stage of src/kernel/trace.h. The host
// (src/vulkan/vulkan_renderer.cpp) records the stages and slices of the cylinder
// list as a sequence of dispatches.
#extension GL_GOOGLE_include_directive : require

#define real float
#include "kernel/bridge.h"
#include "kernel/layout.h"
#include "kernel/ray.h"
#include "kernel/cylinder.h"
#include "kernel/camera.h"
#include "kernel/shading.h"

layout(local_size_x = WORKGROUP_WIDTH, local_size_y = WORKGROUP_HEIGHT) in;

layout(std140, binding = 0) uniform Frame { FrameParams frame; };
layout(std430, binding = 1) readonly buffer Cylinders { Cylinder cylinders[]; };
layout(std430, binding = 2) readonly buffer Lights { Light lights[]; };
layout(std430, binding = 3) buffer States { TraceState states[]; };
layout(std430, binding = 4) buffer Pixels { PixelOut pixels[]; };
layout(push_constant) uniform Dispatch { DispatchParams dispatch; };

#define SCENE_IN
#define SCENE_ARG
#define CYLINDER(i) cylinders[i]
#define LIGHT(i) lights[i]
#include "kernel/trace.h"

// lavapipe hands each thread a contiguous run of workgroups, so neighbouring
// workgroups (one expensive region of the image) would land on one thread.
// A stride coprime to the count, chosen by the host, spreads them out.
uvec2 shuffled_workgroup() {
    uint count = dispatch.workgroups_x * dispatch.workgroups_y;
    uint linear = gl_WorkGroupID.y * dispatch.workgroups_x + gl_WorkGroupID.x;
    uint spread = (linear * dispatch.shuffle_stride) % count;
    return uvec2(spread % dispatch.workgroups_x, spread / dispatch.workgroups_x);
}

void main() {
    uvec2 local = shuffled_workgroup() * gl_WorkGroupSize.xy + gl_LocalInvocationID.xy;
    if (local.x >= dispatch.tile_width || local.y >= dispatch.tile_height) {
        return;
    }
    uint index = local.y * dispatch.tile_width + local.x;
    uint px = dispatch.tile_x + local.x;
    uint py = dispatch.tile_y + local.y;
    if (dispatch.stage == STAGE_WHOLE_PIXEL) {
        PixelOut pixel;
        trace_pixel(frame, px, py, pixel);
        pixels[index] = pixel;
        return;
    }
    TraceState state = states[index];
    PixelOut pixel = pixels[index];
    run_stage(frame, dispatch, px, py, state, pixel);
    states[index] = state;
    pixels[index] = pixel;
}
