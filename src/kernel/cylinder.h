// Ray / capped-cylinder intersection, after the note "Cylinder Intersection in
// Raytracing" (shared/seeds/000_1d0739cd4eeae1c3.txt), whose equations are cited by
// number. Kernel header: see bridge.h for the rules.
//
// The note intersects the lateral surface and the two cap discs separately and keeps
// the nearer cap. That is wrong when the ray starts between the cap planes (the
// nearer cap t is then negative and the far cap is the one hit), and testing
// "alpha in [0, h]" and "inside the disc" separately can let a ray slip between side
// and cap at the rim. Instead the solid is treated as the intersection of two
// intervals along the ray: where it is inside the infinite cylinder (eq. 5) and where
// it is between the cap planes (eq. 8). Entry is the larger start, exit the smaller
// end, and whichever bound won names the part hit; the rim cannot leak.

struct CylinderShape {
    vec3 base;    // C_B
    vec3 axis;    // n, unit
    real height;  // h: C_T = C_B + h n
    real radius;  // r
    bool capped;  // false: an open tube, seen from inside too
};

// A parameter interval [lo, hi] along a ray, with the part each end lies on.
struct Span {
    bool hit;
    real lo;
    real hi;
    int lo_part;
    int hi_part;
};

// Ray components relative to the cylinder, shared by both intervals and the normal.
struct AxisFrame {
    real xn;   // X.n, X = O - C_B (eq. 4)
    real dn;   // D.n
    vec3 xp;   // v = X - n (X.n): X across the axis
    vec3 dp;   // u = D - n (D.n): D across the axis
};

INLINE AxisFrame axis_frame(IN(Ray) ray, IN(CylinderShape) cyl) {
    AxisFrame f;
    vec3 x = ray.origin - cyl.base;
    f.xn = dot(x, cyl.axis);
    f.dn = dot(ray.dir, cyl.axis);
    f.xp = x - cyl.axis * f.xn;
    f.dp = ray.dir - cyl.axis * f.dn;
    return f;
}

INLINE Span unbounded_span(int part) {
    Span s;
    s.hit = true;
    s.lo = -UNBOUNDED;
    s.hi = UNBOUNDED;
    s.lo_part = part;
    s.hi_part = part;
    return s;
}

INLINE Span empty_span() {
    Span s = unbounded_span(PART_NONE);
    s.hit = false;
    return s;
}

// The roots of a t^2 + 2 b t + c, whose discriminant b^2 - a c is `disc` >= 0, as the
// span between them: from q = -(b + sign(b) sqrt(disc)), t = q / a and c / q, so
// neither root subtracts nearly equal numbers; a double root at t_closest = -b / a
// where q is 0 (b = 0 and disc = 0: a tangent ray that touches at its origin).
INLINE Span root_span(real a, real b, real c, real disc, real t_closest, int part) {
    real q = b >= real(0) ? -(b + sqrt(disc)) : sqrt(disc) - b;
    Span s = unbounded_span(part);
    if (q == real(0)) {
        s.lo = t_closest;
        s.hi = t_closest;
        return s;
    }
    real t0 = q / a;
    // c / q may exceed the float range for a tangent ray far from its closest point:
    // such a root lies beyond UNBOUNDED, and is taken to be there.
    // (abs(c) * TINY < abs(q) is |c / q| < UNBOUNDED, written so that nothing overflows.)
    real t1 = abs(c) * TINY < abs(q) ? c / q : ((c < real(0)) == (q < real(0)) ? UNBOUNDED : -UNBOUNDED);
    s.lo = min(t0, t1);
    s.hi = max(t0, t1);
    return s;
}

// Where the ray is inside the infinite cylinder: (t u + v)^2 <= r^2.
// a = u.u, k = u.v and c = v.v - r^2 (eq. 5-7), but u and v are formed as vectors
// first: eq. 6's D.D - (D.n)^2 cancels catastrophically when D is nearly parallel
// to n. The discriminant k^2 - a c is rewritten as a (r - l)(r + l), with l the
// distance from the axis at the ray's closest approach, so it does not lose all
// its digits when the cylinder is far away (k^2 and a c are then huge and nearly
// equal). The roots come from root_span. (c itself subtracts nearly equal numbers,
// for a ray that starts on the surface: that root is then near 0, where an absolute
// error of the size of the coordinates is all that float can offer anyway.)
INLINE Span lateral_span(IN(AxisFrame) f, real radius) {
    real a = dot(f.dp, f.dp);
    real c = dot(f.xp, f.xp) - radius * radius;
    if (a < TINY) {
        // Parallel to the axis (the note's a = 0): inside for every t, or never.
        // Below TINY the side would be crossed beyond any validated coordinate.
        return c <= real(0) ? unbounded_span(PART_SIDE) : empty_span();
    }
    real k = dot(f.dp, f.xp);
    real t_closest = -k / a;
    real l = norm(f.xp + f.dp * t_closest);
    real disc = a * (radius - l) * (radius + l);
    if (disc < real(0)) {
        return empty_span();
    }
    return root_span(a, k, c, disc, t_closest, PART_SIDE);
}

// Where the ray is between the planes alpha = lo and alpha = hi, the cap planes 0 and h
// of a cylinder (alpha = t D.n + X.n, eq. 4); each plane is crossed at
// t = (plane - X.n) / D.n (eq. 8).
INLINE Span slab_span(IN(AxisFrame) f, real lo, real hi) {
    if (abs(f.dn) * UNBOUNDED <= abs(f.xn) + max(abs(lo), abs(hi))) {
        // Perpendicular to the axis (D.n = 0), or so nearly that both planes are
        // crossed beyond UNBOUNDED: alpha is X.n for every t that matters.
        return f.xn >= lo && f.xn <= hi ? unbounded_span(PART_NONE) : empty_span();
    }
    real t_bottom = (lo - f.xn) / f.dn;
    real t_top = (hi - f.xn) / f.dn;
    Span s = unbounded_span(PART_NONE);
    bool upward = f.dn > real(0);
    s.lo = upward ? t_bottom : t_top;
    s.hi = upward ? t_top : t_bottom;
    s.lo_part = upward ? PART_BOTTOM : PART_TOP;
    s.hi_part = upward ? PART_TOP : PART_BOTTOM;
    return s;
}

// The solid capped cylinder: the overlap of both spans. Its end points lie on the
// surface; the bound that won says whether on the side or on a cap.
INLINE Span solid_span(IN(Span) lateral, IN(Span) slab) {
    Span s = lateral;
    if (slab.lo > lateral.lo) {
        s.lo = slab.lo;
        s.lo_part = slab.lo_part;
    }
    if (slab.hi < lateral.hi) {
        s.hi = slab.hi;
        s.hi_part = slab.hi_part;
    }
    s.hit = lateral.hit && slab.hit && s.lo <= s.hi;
    return s;
}

// The first of the surface points lo, hi with tmin < t < tmax. For the solid both
// ends are surface points, so a ray starting inside hits at the exit.
INLINE bool first_crossing(IN(Span) s, real tmin, real tmax, OUT(real) t, OUT(int) part) {
    t = s.lo;
    part = s.lo_part;
    if (!s.hit || s.lo <= tmin) {
        t = s.hi;
        part = s.hi_part;
    }
    return s.hit && t > tmin && t < tmax;
}

// An open tube is only the lateral surface, where it lies between the cap planes:
// each root of eq. 5 counts if its alpha (eq. 4) is in [0, h].
INLINE bool on_tube(IN(Span) slab, real t) {
    return slab.hit && t >= slab.lo && t <= slab.hi;
}

INLINE bool tube_crossing(IN(Span) lateral, IN(Span) slab, real tmin, real tmax, OUT(real) t, OUT(int) part) {
    part = PART_SIDE;
    t = lateral.lo;
    bool found = lateral.hit && on_tube(slab, t) && t > tmin;
    if (!found) {
        t = lateral.hi;
        found = lateral.hit && on_tube(slab, t) && t > tmin;
    }
    return found && t < tmax;
}

INLINE vec3 outward_normal(IN(CylinderShape) cyl, IN(AxisFrame) f, real t, int part) {
    if (part == PART_TOP) {
        return cyl.axis;
    }
    if (part == PART_BOTTOM) {
        return -cyl.axis;
    }
    vec3 radial = f.xp + f.dp * t;  // t u + v: from the axis to the hit (eq. 3)
    real len = norm(radial);
    return len > real(0) ? radial / len : cyl.axis;
}

// A cheap test that rejects most misses before any division or square root: the
// ray against the cylinder's bounding sphere, of centre C and radius R. The distance
// from C to the ray is |v x D|, which, unlike |v|^2 - (v.D)^2, does not cancel when
// the sphere is far away; v is formed from C_B - O first, the small difference of
// two possibly large coordinates. The test must never reject a ray that the exact
// test below accepts, so R grows by a slack s = 1e-5 |v|, some 20 times what the
// rounding of v and v x D can reach, through (R + s)^2 <= 1.001 R^2 + 1001 s^2 and
// |v|^2 = (v.D)^2 + |v x D|^2.
INLINE bool may_hit_bounds(IN(Ray) ray, IN(CylinderShape) cyl, real tmin, real tmax) {
    real half_height = cyl.height * real(0.5);
    vec3 v = (cyl.base - ray.origin) + cyl.axis * half_height;
    vec3 d = ray.dir;
    vec3 across = vec3(v.y * d.z - v.z * d.y, v.z * d.x - v.x * d.z, v.x * d.y - v.y * d.x);
    real across_sq = dot(across, across);
    real along = dot(v, d);
    real bound_sq = (half_height * half_height + cyl.radius * cyl.radius) * real(1.001) +
                    real(1.001e-7) * (along * along + across_sq);
    // Along the ray the sphere spans along +- R; squares spare the square root.
    bool ahead = along >= tmin || (along - tmin) * (along - tmin) <= bound_sq;
    bool near_enough = along <= tmax || (along - tmax) * (along - tmax) <= bound_sq;
    return across_sq <= bound_sq && ahead && near_enough;
}

// The nearest surface point with tmin < t < tmax, if any.
INLINE bool intersect_cylinder(IN(Ray) ray, IN(CylinderShape) cyl, real tmin, real tmax, OUT(Hit) hit) {
    hit.t = real(0);
    hit.part = PART_NONE;
    hit.normal = vec3(real(0));
    if (!may_hit_bounds(ray, cyl, tmin, tmax)) {
        return false;
    }
    AxisFrame f = axis_frame(ray, cyl);
    Span lateral = lateral_span(f, cyl.radius);
    real t = real(0);
    int part = PART_NONE;
    // Most rays miss the infinite cylinder: they need not pay for the slab's divisions.
    bool found = lateral.hit;
    if (found) {
        Span slab = slab_span(f, real(0), cyl.height);
        found = cyl.capped ? first_crossing(solid_span(lateral, slab), tmin, tmax, t, part)
                           : tube_crossing(lateral, slab, tmin, tmax, t, part);
    }
    hit.t = t;
    hit.part = found ? part : PART_NONE;
    hit.normal = found ? outward_normal(cyl, f, t, part) : vec3(real(0));
    return found;
}

// Whether light leaving surface point p of this cylinder (outward normal n) towards
// `to_light` is blocked by the cylinder itself. A capped cylinder is convex: light
// leaving through the outer side escapes, light entering the solid is blocked. A tube
// seen from inside is blocked unless the ray leaves through an open end: it meets the
// wall again at the far root of eq. 5, which counts if its alpha is in [0, h].
// Deciding this analytically needs no epsilon offset, so there is no shadow acne.
INLINE bool blocks_itself(IN(CylinderShape) cyl, vec3 p, vec3 n, vec3 to_light) {
    if (dot(n, to_light) > real(0)) {
        return false;
    }
    if (cyl.capped) {
        return true;
    }
    Ray ray;
    ray.origin = p;
    ray.dir = to_light;
    AxisFrame f = axis_frame(ray, cyl);
    Span lateral = lateral_span(f, cyl.radius);
    return lateral.hit && on_tube(slab_span(f, real(0), cyl.height), lateral.hi);
}
