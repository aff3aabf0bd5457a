// Rays and the hit record. Kernel header: see bridge.h for the rules.

// P(t) = origin + t * dir; dir is unit for camera and shadow rays, so t is a distance.
struct Ray {
    vec3 origin;
    vec3 dir;
};

const int PART_NONE = 0;
const int PART_SIDE = 1;    // lateral surface, eq. 1-7
const int PART_BOTTOM = 2;  // cap at the base, eq. 8-9
const int PART_TOP = 3;     // cap at the top, eq. 8-9

struct Hit {
    real t;
    vec3 normal;  // outward unit normal of the surface at the hit
    int part;     // PART_*
};

// A finite value that stands in for "unbounded" in intervals. Coordinates are
// validated to |x| <= 1e9, so no real hit distance comes near it.
const real UNBOUNDED = real(1.0e30);

// Below this the squared length of a ray direction's part across a cylinder axis
// (|u|^2 < 1e-30, so |u| < 1e-15) counts as zero: the ray is parallel to the axis,
// and a wall it would reach lies beyond any validated coordinate.
const real TINY = real(1.0e-30);  // = 1 / UNBOUNDED

INLINE vec3 point_at(IN(Ray) ray, real t) {
    return ray.origin + ray.dir * t;
}

// |v|, written out because GLSL leaves the rounding of length() unspecified.
INLINE real norm(vec3 v) {
    return sqrt(dot(v, v));
}
