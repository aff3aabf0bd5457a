// Camera rays and the sample pattern. Kernel header: see bridge.h for the rules.

// The ray through image position (px + x, py + y), in pixels from the top-left
// corner, with (x, y) the position inside pixel (px, py). The host reduced the
// camera to a corner and per-pixel steps of the origin and the direction (layout.h).
// The offset inside the pixel is added on its own: px + x rounded in float would
// merge neighbouring samples of a pixel far from the image's left edge. A pinhole
// camera's origin steps are zero, so each of its rays starts at the eye exactly.
INLINE Ray camera_ray(IN(CameraRays) cam, uint px, uint py, real x, real y) {
    vec3 dir = cam.corner + cam.step_x * real(px) + cam.step_y * real(py) + (cam.step_x * x + cam.step_y * y);
    Ray ray;
    ray.origin = cam.origin + cam.origin_step_x * real(px) + cam.origin_step_y * real(py) +
                 (cam.origin_step_x * x + cam.origin_step_y * y);
    ray.dir = dir / norm(dir);
    return ray;
}

// Where colour sample `index` of `count` falls within its pixel, in [0, 1)^2: a
// Hammersley point set shifted by half a stratum. x takes the centre of stratum
// `index` of `count`; y is the bit-reversed index (the base-2 radical inverse),
// which for a power-of-two count puts one sample in every stratum of every dyadic
// split of the pixel. Deterministic; one sample is the pixel's centre. Exact in
// both languages: the reversed index has at most 12 significant bits (spp <= 4096).
INLINE void sample_position(uint index, uint count, OUT(real) x, OUT(real) y) {
    real half_stratum = real(0.5) / real(count);
    x = real(index) / real(count) + half_stratum;
    // Below 1 with no wrap needed: r(index) <= 1 - 2^-m with 2^m < 2 count, so
    // r(index) + 0.5 / count < 1.
    y = real(bitfieldReverse(index)) * real(2.3283064365386963e-10) + half_stratum;  // 2^-32
}
