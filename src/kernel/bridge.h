// The bridge that lets the kernel headers compile both as GLSL 4.60 (included by
// shaders/render.comp) and as C++20 with GLM (included by kernel.h).
//
// Rules for kernel code, so that one text means the same thing in both languages:
// - write `real(0.5)`, never a bare floating literal: in C++ a double literal would
//   promote float expressions, and GLM's operators refuse mixed scalar types;
// - pass structs as `IN(T)`, return results through `OUT(T)` / `INOUT(T)`, and mark
//   functions `INLINE`;
// - no swizzles, no struct constructors, no normalize()/inversesqrt() (their
//   rounding is not specified, so the CPU could not match the GPU bit for bit);
// - never produce inf or NaN: branch explicitly before a division.
#ifndef CYLCAST_KERNEL_BRIDGE_H
#define CYLCAST_KERNEL_BRIDGE_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
#include <glm/integer.hpp>
#include <glm/gtc/type_precision.hpp>
#define IN(T) const T &
#define OUT(T) T &
#define INOUT(T) T &
// Forced: the hot loops call these per cylinder, and a call with structs passed
// through the stack costs more than the intersection itself.
#define INLINE [[gnu::always_inline]] inline
#else
#define IN(T) T
#define OUT(T) out T
#define INOUT(T) inout T
#define INLINE
#endif

#endif
