// What a hit receives beyond Lambert's term (shading.h): point lights, Blinn-Phong
// highlights and depth cueing. Kernel header, single precision only: it reads the
// device layout (layout.h). Every result comes from + - * / and sqrt alone, whose
// rounding both languages define, so the backends agree bit for bit; pow() and exp()
// are not used, as GLSL leaves their rounding open.

// The unit direction from `point` towards the light, and how far away the light is
// (UNBOUNDED for a directional one). A point light at the point itself lights
// nothing: the direction is zero, so its cosine is 0.
INLINE vec3 towards_light(IN(Light) light, vec3 point, OUT(real) distance) {
    if (!USES(FEATURE_POINT_LIGHTS) || light.kind == LIGHT_DIRECTIONAL) {
        distance = UNBOUNDED;
        return light.to_light;
    }
    vec3 span = light.to_light - point;
    distance = norm(span);
    if (distance > real(0)) {
        return span / distance;
    }
    return vec3(real(0));
}

// What reaches the point of the light's colour: all of it, or with the inverse-square
// fall-off. The distance is kept off zero (the light on the surface) by a floor that
// still leaves colour / distance^2 far below float overflow (kMaxColor, scene.h).
const real CLOSEST_FALLOFF_SQUARED = real(1.0e-12);
INLINE vec3 arriving_light(IN(Light) light, real distance) {
    if (!USES(FEATURE_POINT_LIGHTS) || light.kind != LIGHT_POINT_INVERSE_SQUARE) {
        return light.color;
    }
    return light.color / max(distance * distance, CLOSEST_FALLOFF_SQUARED);
}

// x^n for a whole n below 2^SHININESS_BITS, by squaring: a fixed run of products
// (no loop, which lavapipe would count against its loop limit: layout.h).
INLINE real power_step(real result, real square, uint n, uint bit) {
    return ((n >> bit) & 1u) != 0u ? result * square : result;
}

INLINE real whole_power(real x, uint n) {
    real r = real(1);
    real s = x;
    r = power_step(r, s, n, 0u);  s = s * s;
    r = power_step(r, s, n, 1u);  s = s * s;
    r = power_step(r, s, n, 2u);  s = s * s;
    r = power_step(r, s, n, 3u);  s = s * s;
    r = power_step(r, s, n, 4u);  s = s * s;
    r = power_step(r, s, n, 5u);  s = s * s;
    r = power_step(r, s, n, 6u);  s = s * s;
    r = power_step(r, s, n, 7u);  s = s * s;
    r = power_step(r, s, n, 8u);  s = s * s;
    r = power_step(r, s, n, 9u);  s = s * s;
    r = power_step(r, s, n, 10u); s = s * s;
    r = power_step(r, s, n, 11u); s = s * s;
    r = power_step(r, s, n, 12u);
    return r;
}

// Blinn-Phong: (N.H)^shininess, H halfway between the light and the viewer. Called only
// for a lit point (N.L > 0, and N faces the viewer), where L + V cannot vanish; its
// rounding still might, and then there is no highlight.
INLINE real blinn_phong(vec3 facing, vec3 to_light, vec3 ray_dir, uint shininess) {
    vec3 halfway = to_light - ray_dir;
    real halfway_norm = norm(halfway);
    if (!(halfway_norm > real(0))) {
        return real(0);
    }
    return whole_power(max(real(0), dot(facing, halfway) / halfway_norm), shininess);
}

// Depth cueing: the colour moved towards the fog's by how far into the fog the hit
// lies; written as a weighted sum, so that before the start it is the colour exactly
// and past the end the fog's.
INLINE vec3 fogged(IN(FrameParams) frame, vec3 color, real distance) {
    if (!USES(FEATURE_FOG) || frame.fog_scale == real(0)) {
        return color;
    }
    real amount = min(real(1), max(real(0), (distance - frame.fog_start) * frame.fog_scale));
    return color * (real(1) - amount) + frame.fog_color * amount;
}
