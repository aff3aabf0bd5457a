#!/usr/bin/env python3
"""Generate the cylcast scene files in scenes/ (scene format version 1).

Standard library only and deterministic: every random choice comes from a
seeded random.Random, so running the script twice writes identical bytes.
All numbers are written with at most 6 significant digits.

Usage: python3 scripts/make_scenes.py [output_dir]   (default: <repo>/scenes)
"""

import math
import os
import random
import sys

SIG_DIGITS = 6
MAX_COORD = 1e9
MAX_FILE_BYTES = 200 * 1024


# --------------------------------------------------------------------------
# number formatting / rounding
# --------------------------------------------------------------------------

def fmt_num(x):
    """Compact text for a number with at most SIG_DIGITS significant digits."""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        x = float(x)
    if not math.isfinite(x):
        raise ValueError("non-finite number %r" % x)
    s = "%.*g" % (SIG_DIGITS, x)
    v = float(s)
    if v == 0.0:
        return "0"  # never write -0
    if v.is_integer() and abs(v) < 1e16:
        return str(int(v))  # 1e+06 -> 1000000
    if "e" in s:
        mant, exp = s.split("e")
        return "%se%d" % (mant, int(exp))  # 1e-05 -> 1e-5
    return s


def rounded(obj):
    """Copy of obj with every number replaced by its written (rounded) value,
    so validation checks exactly what ends up in the file."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, (int, float)):
        return float(fmt_num(obj))
    if isinstance(obj, (list, tuple)):
        return [rounded(v) for v in obj]
    if isinstance(obj, dict):
        return {k: rounded(v) for k, v in obj.items()}
    raise TypeError(type(obj))


def dump(obj):
    """Compact JSON text (no spaces)."""
    if isinstance(obj, bool) or isinstance(obj, (int, float)):
        return fmt_num(obj)
    if isinstance(obj, str):
        return '"%s"' % obj
    if isinstance(obj, (list, tuple)):
        return "[" + ",".join(dump(v) for v in obj) + "]"
    if isinstance(obj, dict):
        return "{" + ",".join('"%s":%s' % (k, dump(v)) for k, v in obj.items()) + "}"
    raise TypeError(type(obj))


def dump_scene(scene):
    """Top-level keys one per line, cylinders one per line."""
    lines = ["{"]
    keys = list(scene.keys())
    for i, k in enumerate(keys):
        comma = "," if i + 1 < len(keys) else ""
        v = scene[k]
        if k in ("cylinders", "tubes"):
            lines.append('"%s":[' % k)
            for j, c in enumerate(v):
                lines.append(dump(c) + ("," if j + 1 < len(v) else ""))
            lines.append("]" + comma)
        else:
            lines.append('"%s":%s%s' % (k, dump(v), comma))
    lines.append("}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# small vector helpers
# --------------------------------------------------------------------------

def add(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def mul(a, s):
    return [a[0] * s, a[1] * s, a[2] * s]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]]


def length(a):
    return math.sqrt(dot(a, a))


def norm(a):
    n = length(a)
    return [a[0] / n, a[1] / n, a[2] / n]


# --------------------------------------------------------------------------
# scene building helpers
# --------------------------------------------------------------------------

def cyl(base, top, radius, color, caps=True):
    """caps: True, False, or an end ("flat", "round", "none") or a pair of them."""
    return {"base": list(base), "top": list(top), "radius": radius,
            "color": list(color), "caps": caps if isinstance(caps, (str, list)) else bool(caps)}


def shape(base, top, radii, color, caps, **extra):
    """A cone (radii [base, top]) or a shape with round or open ends."""
    return dict({"base": list(base), "top": list(top), "radii": list(radii), "color": list(color),
                 "caps": caps}, **extra)


def centered(center, axis_dir, length_, radius, color, caps=True):
    """Cylinder of the given length centred on `center` along axis_dir."""
    d = mul(norm(axis_dir), length_ / 2.0)
    return cyl(sub(center, d), add(center, d), radius, color, caps)


def disc(center_top, radius, thickness, color):
    """A very flat wide capped cylinder (ground) whose top cap is at center_top."""
    base = [center_top[0], center_top[1] - thickness, center_top[2]]
    return cyl(base, center_top, radius, color, True)


def light(direction, color):
    return {"direction": list(direction), "color": list(color)}


def scene(eye, target, up, fov, width, height, spp, background, ambient,
          lights, shadows, cylinders):
    return {
        "version": 1,
        "camera": {"eye": list(eye), "target": list(target), "up": list(up), "fov": fov},
        "image": {"width": width, "height": height, "spp": spp},
        "background": list(background),
        "ambient": ambient,
        "lights": lights,
        "shadows": shadows,
        "cylinders": cylinders,
    }


# --------------------------------------------------------------------------
# validation (on the rounded values that are written)
# --------------------------------------------------------------------------

def check_vec(v, what, limit=MAX_COORD):
    assert isinstance(v, list) and len(v) == 3, what
    for x in v:
        assert isinstance(x, float) and math.isfinite(x) and abs(x) <= limit, (what, v)


def check_color(c, what):
    check_vec(c, what)
    for x in c:
        assert 0.0 <= x <= 1.0, (what, c)


ENDS = ("flat", "round", "none")


def ends_of(caps):
    return caps if isinstance(caps, list) else [caps]


def validate(name, sc, allow_no_lights=False):
    assert sc["version"] == 1
    cam = sc["camera"]
    for k in ("eye", "target", "up"):
        check_vec(cam[k], name + " camera." + k)
    view = sub(cam["target"], cam["eye"])
    assert length(view) > 0, name + ": eye == target"
    up = cam["up"]
    assert length(up) > 0, name + ": zero up"
    sin_angle = length(cross(norm(up), norm(view)))
    assert sin_angle > 1e-3, name + ": up parallel to view direction"
    assert 0.0 < cam["fov"] < 180.0, name + ": fov"
    img = sc["image"]
    assert img["width"] >= 1 and img["height"] >= 1 and img["spp"] >= 1
    check_color(sc["background"], name + " background")
    assert 0.0 <= sc["ambient"] <= 1.0
    assert isinstance(sc["shadows"], bool)
    if not allow_no_lights:
        assert len(sc["lights"]) >= 1, name + ": needs a light"
    for L in sc["lights"]:
        check_vec(L["direction"], name + " light.direction")
        assert length(L["direction"]) > 0, name + ": zero light direction"
        check_vec(L["color"], name + " light.color")
        assert all(x >= 0 for x in L["color"])
    assert len(sc["cylinders"]) >= 1
    for i, c in enumerate(sc["cylinders"]):
        w = "%s cylinder %d" % (name, i)
        check_vec(c["base"], w + " base")
        check_vec(c["top"], w + " top")
        round_ends = c["caps"] == "round"
        assert c["base"] != c["top"] or round_ends, w + ": base == top"
        radii = c["radii"] if "radii" in c else [c["radius"], c["radius"]]
        assert all(0 <= r <= MAX_COORD for r in radii) and max(radii) > 0, w + ": radius"
        check_color(c["color"], w + " color")
        assert isinstance(c["caps"], bool) or all(e in ENDS for e in ends_of(c["caps"])), w + ": caps"
    for i, t in enumerate(sc.get("tubes", [])):
        w = "%s tube %d" % (name, i)
        for p in t["points"]:
            check_vec(p, w + " point")
        assert len(t.get("radii", t["points"])) == len(t["points"]), w + ": radii"


# --------------------------------------------------------------------------
# the scenes
# --------------------------------------------------------------------------

def make_demo():
    """DNA-like double helix built only from cylinders (bonds + short fat
    'atoms'), on a pedestal and a ground disc, two coloured lights."""
    cyls = []
    cyls.append(disc([0, 0, 0], 9.0, 0.15, [0.55, 0.52, 0.48]))          # ground
    cyls.append(cyl([0, 0, 0], [0, 0.3, 0], 2.4, [0.35, 0.37, 0.42]))     # pedestal
    cyls.append(cyl([0, 0.3, 0], [0, 0.45, 0], 2.1, [0.45, 0.47, 0.52]))

    n = 20
    R = 1.7
    dtheta = math.radians(36.0)
    rise = 0.34
    y0 = 0.95
    offset = math.radians(160.0)
    strand_a = [0.88, 0.56, 0.22]
    strand_b = [0.26, 0.56, 0.84]
    atom = [0.92, 0.91, 0.88]
    pairs = [([0.86, 0.26, 0.30], [0.96, 0.80, 0.32]),   # A-T
             ([0.30, 0.76, 0.46], [0.58, 0.42, 0.86])]   # G-C
    rng = random.Random(1953)

    def node(k, phase):
        t = k * dtheta + phase
        return [R * math.cos(t), y0 + k * rise, R * math.sin(t)]

    def tangent(k, phase):
        t = k * dtheta + phase
        return [-R * math.sin(t) * dtheta, rise, R * math.cos(t) * dtheta]

    for phase, col in ((0.0, strand_a), (offset, strand_b)):
        for k in range(n):
            p = node(k, phase)
            cyls.append(centered(p, tangent(k, phase), 0.24, 0.27, atom))
            if k + 1 < n:
                cyls.append(cyl(p, node(k + 1, phase), 0.12, col, "round"))
    # base pairs: two half-rungs meeting at a small central "atom"
    for k in range(n):
        a = node(k, 0.0)
        b = node(k, offset)
        m = mul(add(a, b), 0.5)
        c1, c2 = pairs[rng.randrange(2)]
        if rng.random() < 0.5:
            c1, c2 = c2, c1
        cyls.append(cyl(a, m, 0.085, c1, "round"))
        cyls.append(cyl(m, b, 0.085, c2, "round"))
        cyls.append(centered(m, sub(b, a), 0.12, 0.13, atom))

    lights = [light([-0.55, -1.0, -0.45], [1.0, 0.86, 0.72]),
              light([0.9, -0.45, -0.25], [0.28, 0.38, 0.62])]
    sc = scene(eye=[7.5, 5.6, 10.5], target=[0, 3.8, 0], up=[0, 1, 0], fov=40,
               width=800, height=600, spp=4,
               background=[0.12, 0.14, 0.18], ambient=0.35,
               lights=lights, shadows=True, cylinders=cyls)
    return with_figure(sc, {"ambient_occlusion": {"samples": 8, "distance": 2},
                            "material": {"specular": 0.35, "shininess": 48}})


def with_figure(sc, figure):
    """The scene with the figure's keys after "ambient", where the format lists them."""
    out = {}
    for k, v in sc.items():
        out[k] = v
        if k == "ambient":
            out.update(figure)
    return out


def make_inside_cylinder():
    """Camera inside an open tube which is itself inside a big closed capped
    cylinder; more cylinders inside.  The closed hull blocks every directional
    light, so with shadows on, the correct image is ambient-only."""
    cyls = [
        cyl([0, -4, 0], [0, 6, 0], 10.0, [0.80, 0.78, 0.72], True),       # hull
        cyl([0, 0.5, 3.5], [0, 0.5, 0.5], 1.2, [0.30, 0.60, 0.80], False),    # tube round eye
        cyl([-3, -4, -6], [-3, 6, -6], 0.6, [0.85, 0.30, 0.25], True),     # floor-to-ceiling pillar
        cyl([2.5, -4, -7], [2.5, 6, -7], 0.8, [0.30, 0.75, 0.35], True),
        cyl([-8, 1, -5], [8, 1, -5], 0.35, [0.90, 0.80, 0.30], True),      # horizontal pipe
        cyl([2, -4, -5], [2, -2.5, -5], 1.0, [0.60, 0.35, 0.80], True),    # stool on the floor
        cyl([-2, -3, -8], [1, 0, -7], 0.7, [0.95, 0.55, 0.20], False),     # tilted open tube
        cyl([0, 3, -6], [0, 6, -6], 1.5, [0.40, 0.40, 0.90], True),        # hanging from the ceiling
        cyl([-5, -4, -4], [-5, -1, -4], 1.5, [0.70, 0.70, 0.20], True),
    ]
    lights = [light([-0.3, -1.0, -0.2], [1, 1, 1])]
    return scene(eye=[0.3, 0.6, 2], target=[-0.4, 0.3, -6], up=[0, 1, 0], fov=80,
                 width=160, height=120, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.3,
                 lights=lights, shadows=True, cylinders=cyls)


def make_axis_view():
    """Eye at (5,5,5) looking at the origin: the view axis is the diagonal
    x=y=z, which is the axis of several capped/open cylinders; other cylinders
    have axis lines through the eye in other directions (all exact dyadic
    coordinates, so the eye lies exactly on each axis line)."""
    eye = [5.0, 5.0, 5.0]
    cyls = [
        # on the view axis (diagonal)
        cyl([0, 0, 0], [1, 1, 1], 0.5, [0.85, 0.25, 0.25], True),
        cyl([-1, -1, -1], [-2, -2, -2], 1.25, [0.25, 0.75, 0.30], False),
        cyl([2, 2, 2], [3, 3, 3], 0.25, [0.95, 0.85, 0.30], False),
        cyl([-4, -4, -4], [-6, -6, -6], 3.0, [0.30, 0.40, 0.85], True),
        cyl([-3, -3, -3], [-3.5, -3.5, -3.5], 2.0, [0.80, 0.50, 0.20], False),
    ]
    # other axis lines through the eye: eye + t*dir, dyadic dir and t
    others = [
        ([-1.0, -0.75, -1.25], 4.0, 4.5, 0.3, [0.75, 0.30, 0.80], True),
        ([-1.0, -0.75, -1.25], 6.0, 7.0, 0.6, [0.30, 0.80, 0.80], False),
        ([-1.25, -1.0, -0.75], 3.0, 3.5, 0.25, [0.95, 0.60, 0.60], True),
        ([-0.75, -1.25, -1.0], 5.0, 6.0, 0.5, [0.60, 0.95, 0.50], False),
        ([-0.75, -1.0, -1.25], 2.0, 2.25, 0.125, [0.95, 0.95, 0.95], True),
    ]
    for d, t0, t1, r, col, caps in others:
        cyls.append(cyl(add(eye, mul(d, t0)), add(eye, mul(d, t1)), r, col, caps))
    # a floor so shadows land somewhere, its axis parallel to nothing above
    cyls.append(disc([0, -7, 0], 20.0, 0.5, [0.6, 0.6, 0.6]))
    lights = [light([-0.2, -1.0, -0.4], [1, 1, 1])]
    return scene(eye=eye, target=[0, 0, 0], up=[0, 1, 0], fov=40,
                 width=160, height=120, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_grazing():
    """Camera at the origin looking down -z, fov 90, 192x128: every pixel ray
    has direction (sx, sy, -1) with sx, sy odd multiples of 1/128 (assuming
    pixel centres at half-integer offsets), so silhouettes and planes can be
    placed exactly on pixel-centre rays."""
    W, H = 192, 128
    cyls = []
    cyls.append(disc([0, -4, -20], 30.0, 0.5, [0.55, 0.55, 0.5]))  # ground

    # 1. cap planes at eye height (y = 0): rays near-parallel to the cap
    cyls.append(cyl([-3, -4, -8], [-3, 0, -8], 1.0, [0.85, 0.3, 0.25]))
    cyls.append(cyl([2.5, 0, -10], [2.5, 3, -10], 1.2, [0.3, 0.75, 0.35]))
    cyls.append(cyl([0, -1, -30], [0, 0, -30], 4.0, [0.3, 0.4, 0.85]))

    # 2. tilted cap planes that contain the eye and a whole row of pixel rays
    #    (row slope +-5/128): rays lie exactly in the cap plane
    s = 5.0 / 128.0
    cyls.append(cyl([-1.5, 16 * s, -16], [-1.5, 16 * s + 3.2, -16 + 3.2 * s], 1.0,
                    [0.9, 0.8, 0.3]))
    cyls.append(cyl([1.5, -16 * s, -16], [1.5, -16 * s - 3.2, -16 - 3.2 * s], 1.0,
                    [0.8, 0.45, 0.85]))

    # 3. vertical cylinders whose two silhouettes are tangent to the planes of
    #    two pixel columns (slopes odd/128); horizontal ones tangent to rows
    def tangent_circle(s1, s2, dist):
        a1, a2 = math.atan(s1), math.atan(s2)
        am = 0.5 * (a1 + a2)
        return dist * math.sin(am), -dist * math.cos(am), dist * math.sin(0.5 * abs(a2 - a1))

    for (k1, k2, D, y0, y1, col) in [(-11, -3, 12.0, -4, 1.5, [0.9, 0.5, 0.2]),
                                     (7, 15, 20.0, -4, 2.0, [0.2, 0.7, 0.8]),
                                     (-63, -45, 9.0, -4, 0.75, [0.7, 0.7, 0.3]),
                                     (91, 101, 6.0, -4, -1.0, [0.5, 0.3, 0.9])]:
        x, z, r = tangent_circle(k1 / 128.0, k2 / 128.0, D)
        cyls.append(cyl([x, y0, z], [x, y1, z], r, col))
    for (k1, k2, D, x0, x1, col) in [(21, 31, 10.0, -12, 12, [0.95, 0.95, 0.95]),
                                     (-61, -55, 7.0, -9, -2, [0.3, 0.9, 0.5])]:
        y, z, r = tangent_circle(k1 / 128.0, k2 / 128.0, D)
        cyls.append(cyl([x0, y, z], [x1, y, z], r, col))

    # 4. a cylinder whose side surface contains a pixel ray: axis parallel to
    #    d = (3/128, 5/128, -1), offset o = (0.1, -0.06, 0) (o . d = 0)
    d = [3.0 / 128.0, 5.0 / 128.0, -1.0]
    o = [0.1, -0.06, 0.0]
    cyls.append(cyl(add(o, mul(d, 12.8)), add(o, mul(d, 128.0)), length(o),
                    [0.95, 0.3, 0.6]))

    # 5. long thin cylinders seen edge-on / nearly end-on at eye height
    cyls.append(cyl([0.25, 0, -6], [20, 0, -6], 0.05, [0.9, 0.9, 0.2]))      # grazed by rows +-1/128
    cyls.append(cyl([-0.5, 0, -3], [-0.5, 0, -200], 0.03, [0.2, 0.9, 0.9]))  # along the view
    cyls.append(cyl([0.75, -0.5, -2], [40, -0.5, -300], 0.02, [0.9, 0.2, 0.9]))
    cyls.append(cyl([-4, -0.2, -25.6], [-4, 0.2, -25.6], 3.0, [0.6, 0.9, 0.6]))  # edge-on disc

    lights = [light([-0.3, -1.0, -0.5], [0.9, 0.9, 0.9]),
              light([1, 0, 0], [0.35, 0.35, 0.4])]  # parallel to every y=const cap
    return scene(eye=[0, 0, 0], target=[0, 0, -1], up=[0, 1, 0], fov=90,
                 width=W, height=H, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_far_thin():
    """Thin cylinders (radius 0.01..0.05) 1000..5000 units away, fov 0.05 deg
    (about 0.02 units per pixel at 3000) so they cover several pixels."""
    rng = random.Random(5000)
    fov = 0.05
    aspect = 160.0 / 120.0
    th = math.tan(math.radians(fov / 2.0))
    cyls = []
    # backdrop disc facing the camera to receive shadows
    cyls.append(cyl([0, 0, -5200], [0, 0, -5199], 2.0, [0.6, 0.6, 0.6]))
    for i in range(30):
        dist = rng.uniform(1000.0, 5000.0)
        hh = dist * th * 0.9
        hw = hh * aspect
        c = [rng.uniform(-hw, hw), rng.uniform(-hh, hh), -dist]
        r = rng.uniform(0.01, 0.05)
        kind = i % 3
        if kind == 0:
            axis = [0, 1, 0]
        elif kind == 1:
            axis = [1, 0, 0]
        else:
            axis = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3)]
        L = rng.uniform(0.3, 1.5) * hh
        col = [rng.uniform(0.3, 1.0) for _ in range(3)]
        cyls.append(centered(c, axis, L, r, col, rng.random() < 0.7))
    # pointing straight away from the camera (seen as dots)
    cyls.append(cyl([0.1, 0.05, -2000], [0.1, 0.05, -2100], 0.04, [1, 1, 0.3]))
    cyls.append(cyl([-0.3, -0.2, -3000], [-0.3, -0.2, -3500], 0.05, [0.3, 1, 1], False))
    lights = [light([0.2, -0.3, -1], [1, 1, 1])]
    return scene(eye=[0, 0, 0], target=[0, 0, -1], up=[0, 1, 0], fov=fov,
                 width=160, height=120, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.15,
                 lights=lights, shadows=True, cylinders=cyls)


def make_huge_far():
    """Radius 1e5 / height 1e5 cylinder seen from ~1e6 away, on a ground disc
    of radius 8e5, plus a normal-size cylinder 15 units in front of the eye
    (integer coordinates near 1e6)."""
    cyls = [
        disc([0, 0, 0], 8e5, 1e3, [0.5, 0.55, 0.5]),
        cyl([0, 0, 0], [0, 1e5, 0], 1e5, [0.8, 0.35, 0.25]),
        cyl([2.5e5, 0, -1e5], [2.5e5, 3e5, -1e5], 3e4, [0.3, 0.5, 0.85], False),
        # normal size, near the eye (eye + ~15 along the view direction)
        cyl([-1, 299995, 999985], [1.5, 299996, 999984], 0.4, [0.95, 0.85, 0.3]),
        cyl([2, 299994, 999980], [2, 299997, 999980], 0.3, [0.3, 0.9, 0.4]),
    ]
    lights = [light([-0.5, -1, -0.3], [1, 1, 1])]
    return scene(eye=[0, 3e5, 1e6], target=[0, 5e4, 0], up=[0, 1, 0], fov=20,
                 width=160, height=120, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_abutting_crossing():
    """Shared endpoints (polyline chain, including collinear joints),
    crossing cylinders (X and + and a z-rod through one point), coincident cap
    planes (stacked cylinders, tops at the same height, bases on the ground's
    top plane) and one exactly duplicated cylinder."""
    cyls = [disc([0, 0, 0], 10.0, 0.3, [0.6, 0.6, 0.58])]
    chain = [[-5, 0.3, -1], [-4, 1.2, -1.5], [-3, 0.5, -0.5], [-2.5, 2, -1],
             [-2.5, 2.5, -1], [-2.5, 3.2, -1], [-3.5, 3.6, -0.5], [-4.5, 2.8, 0.5]]
    for i in range(len(chain) - 1):
        t = i / (len(chain) - 2)
        col = [0.9 - 0.6 * t, 0.3 + 0.4 * t, 0.3 + 0.6 * t]
        cyls.append(cyl(chain[i], chain[i + 1], 0.15, col))
    C = [1, 1.8, -1]
    h = 1.6
    q = h / math.sqrt(2.0)
    cyls += [
        cyl(add(C, [-h, 0, 0]), add(C, [h, 0, 0]), 0.15, [0.9, 0.3, 0.3]),    # +
        cyl(add(C, [0, -h, 0]), add(C, [0, h, 0]), 0.15, [0.3, 0.9, 0.3]),
        cyl(add(C, [-q, -q, 0]), add(C, [q, q, 0]), 0.12, [0.3, 0.3, 0.9]),   # X
        cyl(add(C, [-q, q, 0]), add(C, [q, -q, 0]), 0.12, [0.9, 0.9, 0.3]),
        cyl(add(C, [0, 0, -h]), add(C, [0, 0, h]), 0.15, [0.9, 0.5, 0.9]),    # z rod
    ]
    cyls += [
        # stacked, shared cap plane y=1 (lower one's annulus visible); base on ground plane
        cyl([4, 0, 0.5], [4, 1, 0.5], 0.8, [0.8, 0.6, 0.3]),
        cyl([4, 1, 0.5], [4, 2, 0.5], 0.5, [0.3, 0.6, 0.8]),
        # neighbour whose top is in the same plane y=1
        cyl([5.6, 0, 1.2], [5.6, 1, 1.2], 0.4, [0.6, 0.8, 0.3]),
        # same axis, same radius, stacked (seam at y=0.7)
        cyl([2.6, 0, 2], [2.6, 0.7, 2], 0.4, [0.9, 0.4, 0.2]),
        cyl([2.6, 0.7, 2], [2.6, 1.4, 2], 0.4, [0.2, 0.4, 0.9]),
        # a tube standing on the ground plane and a capped one on top sharing its rim plane
        cyl([0.5, 0, 3], [0.5, 0.8, 3], 0.5, [0.7, 0.7, 0.7], False),
        cyl([0.5, 0.8, 3], [0.5, 1.1, 3], 0.5, [0.9, 0.2, 0.5]),
    ]
    dup = cyl([-1.5, 0, 2.5], [-0.5, 1.2, 2.5], 0.35, [0.4, 0.85, 0.85])
    cyls.append(dup)
    cyls.append(dict(dup))  # exact duplicate
    lights = [light([-0.5, -1, -0.4], [0.9, 0.9, 0.85]),
              light([0.6, -0.7, 0.3], [0.3, 0.3, 0.45])]
    return scene(eye=[0, 5, 11], target=[0, 1.2, 0], up=[0, 1, 0], fov=45,
                 width=200, height=150, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_open_tubes():
    """Open tubes at various angles; one seen down its length (its axis is the
    view axis); a tube with a capped cylinder inside; a tube aligned with the
    key light so its shadow is a ring with a lit centre."""
    L1 = [-0.4, -1.0, -0.3]
    p0 = [2.0, 3.0, 2.0]
    cyls = [
        disc([0, 0, 0], 12.0, 0.2, [0.6, 0.6, 0.55]),
        # on the view axis eye + t*(0,-2,-12): seen through its length
        cyl([0, 2, 6], [0, 1.5, 3], 0.8, [0.85, 0.3, 0.3], False),
        cyl([-6, 1, -2], [-2, 1, -2], 0.7, [0.3, 0.8, 0.35], False),       # along x
        cyl([3, 0.5, -1], [5, 3, -3], 0.6, [0.3, 0.45, 0.9], False),       # tilted
        cyl([-2, 0, 3], [-2, 2, 3], 0.9, [0.9, 0.75, 0.3], False),         # standing
        cyl([4.5, 0.65, 2], [4.5, 0.65, -2], 0.6, [0.7, 0.35, 0.85], False),  # lying along z
        # tube with a capped cylinder inside
        cyl([-1.5, 1, -5.5], [1.5, 1, -2.5], 1.0, [0.8, 0.8, 0.8], False),
        cyl([-0.9, 1, -4.9], [0.9, 1, -3.1], 0.4, [0.95, 0.5, 0.15], True),
        # aligned with the key light: light passes through it
        cyl(p0, add(p0, mul(L1, 1.5)), 0.5, [0.35, 0.8, 0.8], False),
        # a very short wide ring
        cyl([-4, 0, 5], [-4, 0.3, 5], 1.2, [0.9, 0.9, 0.9], False),
    ]
    lights = [light(L1, [1, 0.95, 0.9]),
              light([0.6, -0.8, 0.2], [0.25, 0.3, 0.5])]
    return scene(eye=[0, 3, 12], target=[0, 1, 0], up=[0, 1, 0], fov=50,
                 width=200, height=150, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_random_1000():
    """1000 seeded random cylinders inside the box [-10,10]^3."""
    rng = random.Random(1000)
    cyls = []
    while len(cyls) < 1000:
        base = [rng.uniform(-10, 10) for _ in range(3)]
        z = rng.uniform(-1, 1)
        phi = rng.uniform(0, 2 * math.pi)
        s = math.sqrt(1 - z * z)
        d = [s * math.cos(phi), s * math.sin(phi), z]
        L = rng.uniform(0.3, 4.0)
        top = add(base, mul(d, L))
        r = rng.uniform(0.05, 0.4)
        col = [rng.uniform(0.15, 0.95) for _ in range(3)]
        caps = rng.random() < 0.5
        if any(abs(x) > 10 for x in top):
            continue
        cyls.append(cyl(base, top, r, col, caps))
    lights = [light([-0.4, -1, -0.6], [0.85, 0.85, 0.8]),
              light([0.7, -0.3, 0.4], [0.25, 0.3, 0.5])]
    return scene(eye=[14, 11, 30], target=[0, 0, 0], up=[0, 1, 0], fov=40,
                 width=256, height=192, spp=1,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=True, cylinders=cyls)


def make_multisample():
    """A few cylinders with high-contrast thin edges, spp 4, no shadows."""
    cyls = [
        disc([0, 0, 0], 6.0, 0.1, [0.5, 0.5, 0.5]),
        cyl([-1.5, 0, 0], [-1.5, 1.5, 0], 0.6, [0.9, 0.3, 0.25]),
        cyl([1.2, 0.5, -0.5], [2.2, 0.5, 0.8], 0.5, [0.3, 0.6, 0.9], False),
        cyl([-3, 0.2, 1], [3, 2.6, -1], 0.04, [1, 1, 1]),
        cyl([-3, 2.4, -1], [3, 0.3, 1], 0.06, [1, 0.9, 0.2]),
        cyl([0, 0, -1.5], [0, 2.5, -1.5], 0.3, [0.3, 0.85, 0.4]),
    ]
    lights = [light([-0.5, -1, -0.5], [0.9, 0.85, 0.8]),
              light([0.8, -0.4, 0.2], [0.3, 0.35, 0.6])]
    return scene(eye=[0, 1.5, 7], target=[0, 0.8, 0], up=[0, 1, 0], fov=45,
                 width=160, height=120, spp=4,
                 background=[0.1, 0.1, 0.15], ambient=0.1,
                 lights=lights, shadows=False, cylinders=cyls)


def make_no_lights():
    """No lights: ambient * albedo only, non-black background, one black cylinder."""
    cyls = [
        cyl([-1.5, -1, 0], [-1.5, 1, 0], 0.7, [0.9, 0.3, 0.3]),
        cyl([0.3, -1, -1], [1.8, 0.5, 0.5], 0.5, [0.3, 0.85, 0.4], False),
        cyl([0.5, 0.8, 0.5], [2, 1.2, 0.5], 0.4, [0, 0, 0]),
    ]
    return scene(eye=[0, 1, 6], target=[0, 0, 0], up=[0, 1, 0], fov=45,
                 width=160, height=120, spp=1,
                 background=[0.35, 0.4, 0.5], ambient=0.6,
                 lights=[], shadows=True, cylinders=cyls)


def make_shapes():
    """Every shape beside the cylinder, and a coiled tube of round pieces."""
    cyls = [
        cyl([-4, -1, 0], [-4, 1.5, 0], 0.6, [0.9, 0.3, 0.2], "round"),                    # capsule
        dict(cyl([-2, 0, 0], [-2, 0, 0], 0.9, [0.2, 0.6, 0.9], "round"), specular=0.6),  # sphere
        shape([0, -1, 0], [0, 1.5, 0], [0.9, 0], [0.3, 0.8, 0.3], "flat"),                # cone to a point
        shape([2, -1, 0], [2, 1.5, 0], [0.8, 0.3], [0.8, 0.8, 0.2], "round"),             # round cone
        shape([4, -1, 0], [4, 1.5, 0], [0.3, 0.8], [0.8, 0.3, 0.8], ["round", "flat"]),
        cyl([-3, -2, 2], [3, -2, 2], 0.4, [0.7, 0.7, 0.7], ["none", "round"]),
        cyl([-6, -3.2, -3], [6, -3.2, -3], 0.5, [0.5, 0.5, 0.5]),
    ]
    # A coil of round pieces that share their joint balls, swelling and thinning: one object.
    n = 48
    points = [[1.6 * math.cos(i * 0.4), 2.4 + 0.04 * i, -2 + 1.6 * math.sin(i * 0.4)] for i in range(n + 1)]
    radius = [0.18 + 0.1 * math.sin(i * 0.35) for i in range(n + 1)]
    for i in range(n):
        cyls.append(shape(points[i], points[i + 1], [radius[i], radius[i + 1]], [0.9, 0.55, 0.25], "round",
                          object=0))
    lights = [light([-1, -2, -1], [1, 1, 1]), light([1, -0.5, -1], [0.3, 0.3, 0.35])]
    sc = scene(eye=[0, 3.5, 13], target=[0, 0.8, 0], up=[0, 1, 0], fov=45, width=400, height=300, spp=2,
               background=[0, 0, 0], ambient=0.1, lights=lights, shadows=True, cylinders=cyls)
    return with_figure(sc, {"ambient_occlusion": {"samples": 4}, "material": {"specular": 0.3, "shininess": 40}})


def make_tubes():
    """Polylines as tubes (the format's "tubes"), beside one cylinder."""
    helix = [[2 * math.cos(i * 0.52), -2.5 + 0.09 * i, 2 * math.sin(i * 0.52)] for i in range(60)]
    helix_colors = [[0.2 + 0.7 * i / 59, 0.4, 0.9 - 0.7 * i / 59] for i in range(60)]
    neurite = [[-5 + 0.5 * i, -1.5 + 0.2 * math.sin(i), 1] for i in range(9)]
    tubes = [
        {"points": helix, "radius": 0.3, "colors": helix_colors},
        {"points": neurite, "radii": [0.45 - 0.045 * i for i in range(9)], "color": [0.9, 0.5, 0.2],
         "caps": ["flat", "round"]},
    ]
    rng = random.Random(2019)
    for k in range(4):
        p = [-4.0, 2.6 + 0.25 * k, -1 + 0.4 * k]
        line, colors = [list(p)], []
        for _ in range(10):
            step = [0.8, rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1)]
            p = add(p, step)
            d = norm(step)
            line.append(list(p))
            colors.append([abs(d[0]), abs(d[1]), abs(d[2])])    # by direction, a colour a segment
        tubes.append({"points": line, "radius": 0.1, "colors": colors})
    tubes.append({"points": [[4, -1.5, 0], [4, -1.5, 0]], "radius": 0.7, "color": [0.3, 0.8, 0.4]})  # a sphere
    tubes.append({"points": [[3.5, 1.5, 0.5], [4.5, 0.5, 0.5], [5, 1.5, 0]], "radius": 0.25,
                  "color": [0.8, 0.8, 0.2], "caps": "none"})
    lights = [light([-1, -2, -1], [1, 1, 1]), light([1, -0.5, -1], [0.3, 0.3, 0.35])]
    sc = scene(eye=[0, 1.5, 14], target=[0, 0.3, 0], up=[0, 1, 0], fov=45, width=400, height=300, spp=2,
               background=[0, 0, 0], ambient=0.1, lights=lights, shadows=True,
               cylinders=[cyl([-6, -3.4, -2], [6, -3.4, -2], 0.4, [0.6, 0.6, 0.6])])
    sc["tubes"] = tubes
    return with_figure(sc, {"ambient_occlusion": {"samples": 4}, "material": {"specular": 0.3, "shininess": 40}})


SCENES = [
    ("demo.json", make_demo,
     "README picture: DNA-like double helix of cylinders (bonds + short fat 'atoms'), "
     "pedestal and ground disc, 2 coloured lights, shadows, 800x600 spp 4."),
    ("inside_cylinder.json", make_inside_cylinder,
     "Camera inside an open tube inside a big closed capped cylinder, other cylinders "
     "inside; inner faces, back faces, and a hull that shadows everything (ambient only)."),
    ("axis_view.json", make_axis_view,
     "Eye exactly on the axis lines of capped and open cylinders, including the "
     "diagonal view axis x=y=z (eye (5,5,5)) and other axes through the eye."),
    ("grazing.json", make_grazing,
     "Grazing/tangent rays: silhouettes tangent at pixel-centre columns/rows, a ray "
     "lying on a side surface, cap planes containing the eye and a pixel row, caps at "
     "eye height, edge-on discs and thin rods, a light parallel to the caps."),
    ("far_thin.json", make_far_thin,
     "Thin cylinders (r 0.01-0.05) 1000-5000 units away with fov 0.05 deg: float "
     "precision of far, thin hits and shadows."),
    ("huge_far.json", make_huge_far,
     "Radius/height 1e5 cylinder from 1e6 away on a radius 8e5 ground, plus normal-size "
     "cylinders near the eye at coordinates ~1e6."),
    ("abutting_crossing.json", make_abutting_crossing,
     "Shared endpoints (chain, collinear joints), X/+ crossings through one point, "
     "coincident cap planes, an exactly duplicated cylinder."),
    ("open_tubes.json", make_open_tubes,
     "Open tubes at various angles, one seen down its length, a capped cylinder inside "
     "a tube, a tube aligned with the light (ring shadow)."),
    ("random_1000.json", make_random_1000,
     "1000 seeded random cylinders (r 0.05-0.4, 50% open) in a 20-unit box, 2 lights, "
     "shadows: BVH/throughput and many shadow rays."),
    ("multisample.json", make_multisample,
     "spp 4 on thin high-contrast edges, 2 lights, shadows false."),
    ("no_lights.json", make_no_lights,
     "lights: [] (ambient only), non-black background, a black [0,0,0] cylinder."),
    ("shapes.json", make_shapes,
     "The shapes beside the cylinder: a capsule, a sphere, a cone to a point, a round cone, "
     "a cone with one round and one flat end, a tube open at one end and round at the other, "
     "and a coil of 48 round pieces of changing radius that share their joint balls (one "
     "`object`); 2 spp, occlusion, highlights."),
    ("tubes.json", make_tubes,
     "Tubes (`\"tubes\"`): a helix of 60 points with a colour a point, crossing itself; a "
     "tapering neurite (a radius a point, a flat first end); four streamlines coloured by "
     "direction (a colour a segment); a tube of two equal points (a sphere); an open bent "
     "tube; beside one cylinder. 2 spp, occlusion, highlights."),
]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, os.pardir, "scenes")
    out_dir = os.path.normpath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    for name, fn, _desc in SCENES:
        sc = fn()
        validate(name, rounded(sc), allow_no_lights=(name == "no_lights.json"))
        text = dump_scene(sc)
        assert len(text.encode()) < MAX_FILE_BYTES, name + " too large"
        with open(os.path.join(out_dir, name), "w", newline="\n") as f:
            f.write(text)
        print("%-24s %7d bytes  %4d cylinders" % (name, len(text.encode()), len(sc["cylinders"])))
    readme = ["# Scenes", "",
              "Generated by `scripts/make_scenes.py` (deterministic; rerun it rather than "
              "editing by hand). Scene format version 1.", ""]
    for name, _fn, desc in SCENES:
        readme.append("- `%s` — %s" % (name, desc))
    readme += ["", "Beside them, files to import (docs/importers.md), not made here: `ethanol.pdb`, "
               "`neuron.swc`, `pipes.csv`, and `bundles.tck`, 1000 synthetic streamlines of 40 points "
               "in 24 bundles, written by `bench/make_tractogram.py --streamlines 1000 --points 40 "
               "--seed 3 -o scenes/bundles.tck`."]
    with open(os.path.join(out_dir, "README.md"), "w", newline="\n") as f:
        f.write("\n".join(readme) + "\n")


if __name__ == "__main__":
    main()
