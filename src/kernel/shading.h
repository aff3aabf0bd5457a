// Lambertian shading with ambient light. Kernel header: see bridge.h for the rules.
// color = albedo * (ambient + sum over lights of max(0, N.L) * light colour * visibility)

// The normal on the side the ray came from: the inside of a tube, or of a cylinder
// the camera sits in, is lit like any other surface facing the viewer.
INLINE vec3 facing_normal(vec3 outward, vec3 ray_dir) {
    return dot(outward, ray_dir) > real(0) ? -outward : outward;
}

INLINE real lambert(vec3 facing, vec3 to_light) {
    return max(real(0), dot(facing, to_light));
}

INLINE vec3 shade(vec3 albedo, real ambient, vec3 lit) {
    return albedo * (vec3(ambient) + lit);
}
