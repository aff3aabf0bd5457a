// Cones, round ends and spheres beside the cylinder (ShapeParts below), from
// the same spans as cylinder.h: a shape is the union of convex pieces, each a
// parameter interval along the ray, and the union of intervals cannot leak where two
// pieces meet, at a rim or at the circle where a cone touches a ball. Kernel header:
// see bridge.h for the rules.
//
// The pieces, in the axis frame of the shape's bounding cylinder (CylinderShape):
// - the side: the solid cone |across| <= side_radius + slope alpha, between the
//   planes side_lo and side_hi, closed by a disc at each plane unless that end is open;
// - a ball at each round end.
// With both ends round the cone touches both balls (the host chose it so), and the
// shape is their convex hull; a disc at an end with a ball lies inside that ball.

const int PART_BASE_BALL = 4;
const int PART_TOP_BALL = 5;

// The shape's pieces beside its bounding cylinder's frame, as layout.h's SegmentShape
// holds them in single precision.
struct ShapeParts {
    real slope;        // the side's radius grows by this much a unit of alpha: 0 for a cylinder
    real side_radius;  // the side's radius at alpha = 0
    real side_lo;      // the side lies between the planes alpha = side_lo and alpha = side_hi
    real side_hi;
    real base_ball;    // the radius of the ball at the base end, centred at alpha = base_ball; 0: none
    real top_ball;     // the radius of the ball at the top end, centred at alpha = height - top_ball; 0: none
    uint ends;         // SHAPE_*
};
const uint SHAPE_BASE_OPEN = 1u;  // no disc closes the side at side_lo
const uint SHAPE_TOP_OPEN = 2u;   // nor at side_hi
const uint SHAPE_NO_SIDE = 4u;    // balls alone: a sphere, or a ball that holds the other
const uint SHAPE_CYLINDER = 8u;   // today's cylinder (CylinderDesc::plain), which keeps its shadow rule
const uint SHAPE_HULL = 16u;      // both ends round: the balls lie inside the side's cone

// A ray parallel to a side of the cone (a = 0): across^2 - rho^2 = 2 b t + c is
// linear, so the ray crosses the cone once, at -c / 2b, into the half-line where that is
// negative; on the nappe where rho = e + g t >= 0 (g is not 0 here: |D across| = |g|).
// A crossing or an apex beyond UNBOUNDED is taken to be there.
INLINE real linear_root(real c, real b) {
    return abs(c) * TINY < abs(b) ? -c / b : ((c < real(0)) == (b < real(0)) ? -UNBOUNDED : UNBOUNDED);
}

INLINE Span along_cone_side(real e, real g, real b, real c) {
    real t = linear_root(c, real(2) * b);
    real apex = linear_root(e, g);
    Span s = unbounded_span(PART_SIDE);
    s.lo = b < real(0) ? t : -UNBOUNDED;
    s.hi = b < real(0) ? UNBOUNDED : t;
    s.lo = g > real(0) ? max(s.lo, apex) : s.lo;
    s.hi = g > real(0) ? s.hi : min(s.hi, apex);
    s.hit = s.lo <= s.hi;
    return s;
}

// Where the ray is inside the solid cone: (t u + v)^2 <= rho(t)^2 with rho(t) =
// e + g t, e the cone's radius at the origin's alpha and g = slope D.n, on the nappe
// where rho >= 0. The coefficients are eq. 5-7's with rho in place of r, and the
// discriminant is written as in lateral_span: b^2 - a c = a (rho* - l)(rho* + l) at
// t* = -b / a, with l the distance from the axis there, and the roots are root_span's.
// With slope 0 every operation is lateral_span's, so a cylinder gives its bits. Unlike
// a cylinder's, a is negative for a ray closer to the axis's direction than the cone's
// sides: the solid is then outside the roots, one half-line on each nappe.
INLINE Span cone_span(IN(AxisFrame) f, real radius, real slope) {
    real g = slope * f.dn;
    real e = radius + slope * f.xn;
    real a = dot(f.dp, f.dp) - g * g;
    real c = dot(f.xp, f.xp) - e * e;
    real b = dot(f.dp, f.xp) - e * g;
    if (abs(a) < TINY && (slope == real(0) || abs(b) < TINY)) {
        // Along the axis of a cylinder (or a cone's side itself): inside for every t, or never.
        bool inside = c <= real(0) && (slope == real(0) || e >= real(0));
        return inside ? unbounded_span(PART_SIDE) : empty_span();
    }
    if (abs(a) < TINY) {
        return along_cone_side(e, g, b, c);
    }
    real t_closest = -b / a;
    real l = norm(f.xp + f.dp * t_closest);
    real rho = e + g * t_closest;
    real disc = a * (rho - l) * (rho + l);
    if (a < real(0)) {
        disc = max(disc, real(0));  // a negative one is rounding: the ray passes near the apex
    }
    if (disc < real(0)) {
        return empty_span();
    }
    Span s = root_span(a, b, c, disc, t_closest, PART_SIDE);
    if (a > real(0)) {
        // Between the roots, all on one nappe: the one its middle is on.
        s.hit = slope == real(0) || e + g * (s.lo * real(0.5) + s.hi * real(0.5)) >= real(0);
        return s;
    }
    // Outside the roots: the half-line where rho grows without bound.
    real lo = s.lo;
    s.lo = g > real(0) ? s.hi : -UNBOUNDED;
    s.hi = g > real(0) ? UNBOUNDED : lo;
    return s;
}

// From the ball's centre, at alpha = at on the axis, to the ray's point at t.
INLINE vec3 from_ball_centre(IN(AxisFrame) f, vec3 axis, real at, real t) {
    return f.xp + f.dp * t + axis * (f.xn + f.dn * t - at);
}

// Where the ray is inside the ball of radius r centred at alpha = at, by the same
// steps as lateral_span: the discriminant from the distance l of the closest approach,
// the roots from root_span.
INLINE Span ball_span(IN(Ray) ray, IN(AxisFrame) f, vec3 axis, real at, real r, int part) {
    vec3 v = from_ball_centre(f, axis, at, real(0));
    real a = dot(ray.dir, ray.dir);
    real b = dot(ray.dir, v);
    real c = dot(v, v) - r * r;
    if (a < TINY) {
        return empty_span();  // no direction: only a query of nothing asks this
    }
    real t_closest = -b / a;
    real l = norm(v + ray.dir * t_closest);
    real disc = a * (r - l) * (r + l);
    if (disc < real(0)) {
        return empty_span();
    }
    return root_span(a, b, c, disc, t_closest, part);
}

// Two pieces of a convex shape, both met: the ray is inside the shape from the first
// entry to the last exit.
INLINE Span union_span(IN(Span) a, IN(Span) b) {
    if (!a.hit) {
        return b;
    }
    Span s = a;
    if (b.hit && b.lo < a.lo) {
        s.lo = b.lo;
        s.lo_part = b.lo_part;
    }
    if (b.hit && b.hi > a.hi) {
        s.hi = b.hi;
        s.hi_part = b.hi_part;
    }
    return s;
}

INLINE Span end_ball(IN(Ray) ray, IN(CylinderShape) cyl, IN(ShapeParts) shape, IN(AxisFrame) f, bool base) {
    real r = base ? shape.base_ball : shape.top_ball;
    real at = base ? r : cyl.height - r;
    return ball_span(ray, f, cyl.axis, at, r, base ? PART_BASE_BALL : PART_TOP_BALL);
}

// The union of the pieces along the ray, or of as many as decide its bounds. Where
// the balls lie inside the side's cone (SHAPE_HULL), a ray that misses the cone misses
// the shape, and a ball can move a bound of the side's span only where that bound is
// on the plane of the ball's end: only there is the ray inside the cone beyond the
// side. A bound on the side itself is final, and so is the entry, when it lies on the
// side beyond tmin, for a ray that needs no exit: the other ball is then not tested
// either. Both backends run this one text, so what is skipped is skipped on both.
INLINE Span shape_span(IN(Ray) ray, IN(CylinderShape) cyl, IN(ShapeParts) shape, IN(AxisFrame) f, real tmin,
                       bool exit_needed) {
    bool hull = (shape.ends & SHAPE_HULL) != 0u;
    Span s = empty_span();
    Span lateral = empty_span();
    Span slab = empty_span();
    if ((shape.ends & SHAPE_NO_SIDE) == 0u) {
        lateral = cone_span(f, shape.side_radius, shape.slope);
    }
    // Most rays miss the cone: they need not pay for the slab's divisions.
    if (lateral.hit) {
        slab = slab_span(f, shape.side_lo, shape.side_hi);
        s = solid_span(lateral, slab);
    }
    if (hull && !lateral.hit) {
        return s;
    }
    bool entry_final = s.hit && s.lo_part == PART_SIDE && s.lo > tmin && !exit_needed;
    // Across the axis beyond a plane (no slab), the side's bounds name no end.
    bool anywhere = !hull || !slab.hit;
    bool base = anywhere || s.lo_part == PART_BOTTOM || (!entry_final && s.hi_part == PART_BOTTOM);
    bool top = anywhere || s.lo_part == PART_TOP || (!entry_final && s.hi_part == PART_TOP);
    if (base && shape.base_ball > real(0)) {
        s = union_span(s, end_ball(ray, cyl, shape, f, true));
    }
    if (top && shape.top_ball > real(0)) {
        s = union_span(s, end_ball(ray, cyl, shape, f, false));
    }
    return s;
}

// A bound of the span lies on the surface unless it is the plane of an open end.
INLINE bool on_surface(IN(ShapeParts) shape, int part) {
    uint open = part == PART_BOTTOM ? SHAPE_BASE_OPEN : (part == PART_TOP ? SHAPE_TOP_OPEN : 0u);
    return (shape.ends & open) == 0u;
}

INLINE bool is_closed(IN(ShapeParts) shape) {
    return (shape.ends & (SHAPE_BASE_OPEN | SHAPE_TOP_OPEN)) == 0u;
}

// The first bound with tmin < t < tmax that lies on the surface: first_crossing for a
// closed shape; for an open one, a ray that enters or leaves through an open end meets
// the wall at the other bound, or not at all (tube_crossing, for the same rays).
INLINE bool shape_crossing(IN(Span) s, IN(ShapeParts) shape, real tmin, real tmax, OUT(real) t, OUT(int) part) {
    t = s.lo;
    part = s.lo_part;
    if (!s.hit || s.lo <= tmin || !on_surface(shape, part)) {
        t = s.hi;
        part = s.hi_part;
    }
    return s.hit && t > tmin && t < tmax && on_surface(shape, part);
}

// A disc at an end with a ball lies inside the ball: rounding alone lets the ray meet
// it first, near the rim, where the ball's normal is the surface's. The side's outward
// normal is the gradient of across^2 - rho^2, across - rho slope n: no square root
// beyond the one that makes it unit, and for a cylinder every operation is
// outward_normal's. One vector for every part, made unit once: lavapipe runs every
// part's code for every lane.
INLINE vec3 shape_normal(IN(CylinderShape) cyl, IN(ShapeParts) shape, IN(AxisFrame) f, real t, int part) {
    bool base_ball = part == PART_BASE_BALL || (part == PART_BOTTOM && shape.base_ball > real(0));
    bool top_ball = part == PART_TOP_BALL || (part == PART_TOP && shape.top_ball > real(0));
    bool ball = base_ball || top_ball;
    real at = base_ball ? shape.base_ball : cyl.height - shape.top_ball;
    vec3 radial = f.xp + f.dp * t;
    real rho = shape.side_radius + shape.slope * (f.xn + f.dn * t);
    vec3 side = shape.slope != real(0) ? radial - cyl.axis * (shape.slope * rho) : radial;
    vec3 v = ball ? from_ball_centre(f, cyl.axis, at, t) : side;
    real len = norm(v);
    vec3 n = len > real(0) ? v / len : cyl.axis;
    if (!ball && part == PART_TOP) {
        n = cyl.axis;
    }
    if (!ball && part == PART_BOTTOM) {
        n = -cyl.axis;
    }
    return n;
}

// A shape against a camera ray (`nearest`: the nearest surface point with
// 0 < t < tmax, with its normal), or against a shadow or occlusion ray leaving another
// shape's surface (whether it blocks the ray before tmax). That ray starts on the
// surface the camera sees, which lies outside every closed solid but by rounding: a
// closed shape that is not a cylinder blocks it only by being entered, so a ray
// leaving a joint ball that two pieces of a tube share, each rounding it its own way,
// is not blocked by the other piece's copy. A cylinder keeps cylinder.h's rule, exit
// included, as in a scene with no other shapes.
INLINE bool hit_shape(IN(Ray) ray, IN(CylinderShape) cyl, IN(ShapeParts) shape, real tmax, bool nearest,
                      OUT(Hit) hit) {
    hit.t = real(0);
    hit.part = PART_NONE;
    hit.normal = vec3(real(0));
    if (!may_hit_bounds(ray, cyl, real(0), tmax)) {
        return false;
    }
    AxisFrame f = axis_frame(ray, cyl);
    bool entered_only = !nearest && is_closed(shape) && (shape.ends & SHAPE_CYLINDER) == 0u;
    // An open shape's crossing may be its exit: a ray that enters through the open end.
    Span s = shape_span(ray, cyl, shape, f, real(0), !entered_only && !is_closed(shape));
    if (entered_only) {
        return s.hit && s.lo > real(0) && s.lo < tmax;
    }
    real t = real(0);
    int part = PART_NONE;
    bool found = shape_crossing(s, shape, real(0), tmax, t, part);
    hit.t = found ? t : real(0);
    hit.part = found ? part : PART_NONE;
    hit.normal = found ? shape_normal(cyl, shape, f, t, part) : vec3(real(0));
    return found;
}

// blocks_itself for a shape: a closed one is convex, so light leaving through its
// surface escapes and light entering it is blocked; into an open one, light escapes
// only where it leaves through an open end.
INLINE bool shape_blocks_itself(IN(CylinderShape) cyl, IN(ShapeParts) shape, vec3 p, vec3 n, vec3 to_light) {
    if (dot(n, to_light) > real(0)) {
        return false;
    }
    if (is_closed(shape)) {
        return true;
    }
    Ray ray;
    ray.origin = p;
    ray.dir = to_light;
    AxisFrame f = axis_frame(ray, cyl);
    Span s = shape_span(ray, cyl, shape, f, real(0), true);
    return s.hit && on_surface(shape, s.hi_part);
}
