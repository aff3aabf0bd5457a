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

// Sample `cell` of `cells` strata along one pixel edge sits at the centre of its
// stratum: a deterministic stratified pattern, which is the pixel centre for 1x1.
INLINE real stratum_centre(uint pixel, uint cell, uint cells) {
    return real(pixel) + (real(cell) + real(0.5)) / real(cells);
}
