// Camera rays and the sample pattern. Kernel header: see bridge.h for the rules.

// The ray through image position (x, y), in pixels from the top-left corner.
// The host reduced the pinhole camera to corner and per-pixel steps (layout.h).
INLINE Ray camera_ray(IN(CameraRays) cam, real x, real y) {
    vec3 dir = cam.corner + cam.step_x * x + cam.step_y * y;
    Ray ray;
    ray.origin = cam.eye;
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
    y = real(bitfieldReverse(index)) * real(2.3283064365386963e-10) + half_stratum;  // 2^-32
    if (y >= real(1)) {
        y = y - real(1);
    }
}
