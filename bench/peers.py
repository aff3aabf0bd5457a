#!/usr/bin/python3
"""cylcast against its peers: POV-Ray 3.7, Tachyon and an Embree 3 program.

For each cylinder count N it writes one seeded random scene in cylcast's JSON format,
converts it to POV-Ray SDL and Tachyon's .dat format, renders it with every tool as a
separate process (scene file in, PNG out), and prints one table: whole-process wall
time, each tool's own load / build / render split, Mrays/s, peak RSS, and cylcast's
ratio to each peer. It then checks that every tool drew the same picture, by comparing
id images pixel by pixel (away from silhouettes, and over the whole image), and exits 1
if one did not.

    bench/peers.py --quick                   # smoke check: N = 1, 100 at 480x270
    bench/peers.py                           # N = 1, 100, 10^4, 10^6 at 1920x1080
    bench/peers.py --counts 1000000 --tools pov,tachyon,embree
    bench/peers.py --counts 10000,1000000 --ao 16   # ambient occlusion: cylcast and Tachyon

Python 3 standard library only (runs with Debian's /usr/bin/python3).
See bench/README.md for what is measured and why.
"""

import argparse
import math
import mmap
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import time
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ALL_TOOLS = ["vulkan", "cpu", "pov", "tachyon", "embree"]
AO_TOOLS = ["vulkan", "cpu", "tachyon"]  # the tools that render the scene's ambient occlusion (--ao)
THREADS = 2  # every tool gets the same number of threads: the machine's 2 cores
LIGHT_DIRECTION = (-1.0, -2.0, -1.5)
# The box the cylinders fill, centred on the origin: 16:9 across the view, so that the
# camera below sees its front face edge to edge in a 1920x1080 image.
BOX = (32.0, 18.0, 18.0)
CAMERA_DISTANCE = 34.0
FOV = 40.0
# Expected number of cylinders a camera ray through the box passes: 1.5 covers about
# three quarters of the image, at every N, while most of the picture stays visible.
DEPTH_COMPLEXITY = 1.5


# ---- scenes ------------------------------------------------------------------------

def f32(x):
    """x rounded to float32: every tool then reads the very same numbers."""
    return struct.unpack("f", struct.pack("f", x))[0]


def num(x):
    """9 significant digits: enough to give back the float32 exactly."""
    return "%.9g" % x


def vec(v):
    return "[%s]" % ", ".join(num(c) for c in v)


def unit_vector(rng):
    while True:
        v = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in v))
        if n > 1e-6:
            return [c / n for c in v]


def size_scale(n):
    """The common scale s of length (s * U(0.5, 1.5)) and radius (s * U(0.06, 0.14)).

    A convex body's mean projected area is a quarter of its surface, here about
    pi r l / 2 for a thin cylinder; with E[r l] = 0.1 s^2, N of them cover the box's
    face DEPTH_COMPLEXITY times over when s^2 = 2 c A / (0.1 pi N). So the cylinders
    shrink as N^-1/2 and the picture stays equally full. Capped at half the box width,
    so that N = 1 is one big cylinder, not one larger than the box.
    """
    face = BOX[0] * BOX[1]
    return min(BOX[0] / 2, math.sqrt(2 * DEPTH_COMPLEXITY * face / (0.1 * math.pi * n)))


def random_cylinder(rng, s):
    centre = [rng.uniform(-b / 2, b / 2) for b in BOX]
    axis = unit_vector(rng)
    half = s * rng.uniform(0.5, 1.5) / 2
    base = [f32(c - a * half) for c, a in zip(centre, axis)]
    top = [f32(c + a * half) for c, a in zip(centre, axis)]
    radius = f32(s * rng.uniform(0.06, 0.14))
    color = [f32(rng.uniform(0.2, 0.9)) for _ in range(3)]
    return base, top, radius, color


def lone_cylinder(rng):
    """N = 1: a random mean would mean nothing, so the one rod (24 long, radius 4) lies
    across the view through the box's centre, at a random angle in the image plane:
    about a third of the picture, like the other counts. Seen end-on it would be a disc."""
    angle = rng.uniform(0, math.pi)
    axis = (math.cos(angle), math.sin(angle), 0.0)
    base = [f32(-12 * a) for a in axis]
    top = [f32(12 * a) for a in axis]
    return base, top, f32(4.0), [f32(rng.uniform(0.2, 0.9)) for _ in range(3)]


# Streamlines: STREAMLINE_STEPS segments a line, each starting where the last ended.
STREAMLINE_STEPS = 100
STREAMLINE_STEP = 0.25


def streamline_cylinders(rng, n):
    """Long thin lines of short connected segments, as tractography gives: each line
    starts at a random point and direction, turns a little at every step and bounces off
    the box's walls, and each segment is coloured by its direction, as fibre tracts are
    (|x| red, |y| green, |z| blue). The radius makes the lines cover the picture about
    DEPTH_COMPLEXITY times over, as the random scene does: n segments of length l and
    radius r project to about n l 2r pi/4, so r = c A / (n l pi/2); 0.13 pixel at 10^6."""
    face = BOX[0] * BOX[1]
    radius = f32(DEPTH_COMPLEXITY * face / (n * STREAMLINE_STEP * math.pi / 2))
    half = [b / 2 for b in BOX]
    out = []
    while len(out) < n:
        p = [rng.uniform(-h, h) for h in half]
        d = unit_vector(rng)
        for _ in range(min(STREAMLINE_STEPS, n - len(out))):
            wobble = unit_vector(rng)
            d = normalize([a + 0.35 * w for a, w in zip(d, wobble)])
            q = [a + STREAMLINE_STEP * b for a, b in zip(p, d)]
            for k in range(3):
                if abs(q[k]) > half[k]:
                    d[k] = -d[k]
                    q[k] = p[k] + STREAMLINE_STEP * d[k]
            base, top = [f32(c) for c in p], [f32(c) for c in q]
            if base != top:
                out.append((base, top, radius, [f32(0.15 + 0.8 * abs(c)) for c in d]))
            p = q
    return out


def make_scene(n, width, height, seed, workload="random"):
    rng = random.Random("%d/%d" % (seed, n) if workload == "random" else "%d/%d/%s" % (seed, n, workload))
    s = size_scale(n)
    if workload == "streamlines":
        cylinders = streamline_cylinders(rng, n)
    else:
        cylinders = [lone_cylinder(rng)] if n == 1 else [random_cylinder(rng, s) for _ in range(n)]
    return {
        "width": width, "height": height,
        "eye": (0.0, 0.0, CAMERA_DISTANCE), "target": (0.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0), "fov": FOV,
        "background": (0.1, 0.1, 0.15), "ambient": 0.1,
        "light": LIGHT_DIRECTION, "light_color": (1.0, 1.0, 1.0),
        "cylinders": cylinders,
    }


# ---- ambient occlusion ---------------------------------------------------------------------

def ao_distance(cylinders):
    """The diagonal of the box that holds every cylinder whole: no two points of the scene
    are farther apart, so an occlusion ray of this length reaches every occluder. Tachyon
    0.99's occlusion rays have no length limit (its scene files have no keyword for one),
    so this makes cylcast's bounded rays find what Tachyon's find."""
    lo, hi = [math.inf] * 3, [-math.inf] * 3
    for b, t, r, _ in cylinders:
        for k in range(3):
            lo[k] = min(lo[k], b[k] - r, t[k] - r)
            hi[k] = max(hi[k], b[k] + r, t[k] + r)
    return f32(math.sqrt(sum((h - l) ** 2 for l, h in zip(lo, hi))) * 1.001)


def add_ambient_occlusion(scene, samples):
    scene["ao"] = {"samples": samples, "distance": ao_distance(scene["cylinders"])}


def write_json(scene, path):
    with open(path, "w") as out:
        out.write('{"version": 1,\n')
        out.write(' "camera": {"eye": %s, "target": %s, "up": %s, "fov": %s},\n'
                  % (vec(scene["eye"]), vec(scene["target"]), vec(scene["up"]), num(scene["fov"])))
        out.write(' "image": {"width": %d, "height": %d, "spp": 1},\n' % (scene["width"], scene["height"]))
        out.write(' "background": %s, "ambient": %s,\n' % (vec(scene["background"]), num(scene["ambient"])))
        if scene.get("ao"):
            out.write(' "ambient_occlusion": {"samples": %d, "distance": %s},\n'
                      % (scene["ao"]["samples"], num(scene["ao"]["distance"])))
        out.write(' "lights": [{"direction": %s, "color": %s}],\n' % (vec(scene["light"]), vec(scene["light_color"])))
        out.write(' "shadows": true,\n "cylinders": [\n')
        lines = ['  {"base": %s, "top": %s, "radius": %s, "color": %s, "caps": true}'
                 % (vec(b), vec(t), num(r), vec(c)) for b, t, r, c in scene["cylinders"]]
        out.write(",\n".join(lines))
        out.write("\n ]}\n")


# ---- cylcast's camera, for the converters ----------------------------------------------

def sub(a, b):
    return [x - y for x, y in zip(a, b)]


def scale(a, s):
    return [x * s for x in a]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normalize(a):
    n = math.sqrt(sum(x * x for x in a))
    return [x / n for x in a]


def camera_frame(scene):
    """src/render/frame_setup.cpp camera_rays, in double: the centre ray of pixel
    (px, py) is forward - right hw + up hh + (px + 0.5) 2 hw/W right - (py + 0.5) 2 hh/H up."""
    forward = normalize(sub(scene["target"], scene["eye"]))
    right = normalize(cross(forward, scene["up"]))
    up = cross(right, forward)
    hh = math.tan(math.radians(scene["fov"]) / 2)
    hw = hh * scene["width"] / scene["height"]
    return forward, right, up, hw, hh


def light_position(scene):
    """A point far up the light's beam: POV-Ray's parallel light still starts somewhere."""
    return scale(normalize(scene["light"]), -1000.0)


# ---- POV-Ray 3.7 SDL ----------------------------------------------------------------

def pov_vec(v):
    return "<%s>" % ",".join(num(c) for c in v)


def pov_camera(scene):
    """Explicit location/direction/right/up, no look_at: POV-Ray then shoots
    direction + (x/W - 1/2) right + (1/2 - y/H) up through pixel centres, exactly
    cylcast's ray. (look_at would rebuild right from up x direction, POV-Ray's
    left-handed way, and mirror this right-handed scene.)"""
    forward, right, up, hw, hh = camera_frame(scene)
    return ("camera { perspective location %s direction %s right %s up %s }\n"
            % (pov_vec(scene["eye"]), pov_vec(forward), pov_vec(scale(right, 2 * hw)), pov_vec(scale(up, 2 * hh))))


def write_pov(scene, path, id_colours):
    with open(path, "w") as out:
        out.write("#version 3.7;\n")
        out.write("global_settings { assumed_gamma 1.0 ambient_light rgb 1 max_trace_level 1 }\n")
        out.write(pov_camera(scene))
        if id_colours:
            # Flat colour only: the pixel is exactly the pigment, the id's encoding.
            out.write("background { rgb 0 }\n#default { finish { ambient 1 diffuse 0 specular 0 phong 0 } }\n")
        else:
            out.write("background { rgb %s }\n" % pov_vec(scene["background"]))
            out.write("#default { finish { ambient %s diffuse 1 specular 0 phong 0 } }\n" % num(scene["ambient"]))
            out.write("light_source { %s color rgb %s parallel point_at <0,0,0> }\n"
                      % (pov_vec(light_position(scene)), pov_vec(scene["light_color"])))
        for k, (b, t, r, c) in enumerate(scene["cylinders"]):
            colour = id_colour(k + 1) if id_colours else c
            out.write("cylinder { %s, %s, %s pigment { rgb %s } }\n" % (pov_vec(b), pov_vec(t), num(r), pov_vec(colour)))


def pov_command(pov_file, out_file, scene, id_image):
    # -A: no antialiasing; +WT2: 2 threads; -D: no display; +FN8 / +FP16: 8-bit PNG, or a
    # 16-bit PPM for the id image; File_Gamma=1.0 writes the id colours unencoded.
    fmt = ["+FP16", "File_Gamma=1.0"] if id_image else ["+FN8", "File_Gamma=sRGB"]
    return ["povray", "-I" + pov_file, "-O" + out_file, "+W%d" % scene["width"], "+H%d" % scene["height"],
            "-A", "+WT%d" % THREADS, "-D", "-P", "-V"] + fmt


# ---- Tachyon -------------------------------------------------------------------------

def tachyon_camera(scene):
    """Tachyon builds right = up x view, which points left in a right-handed scene, and
    shoots through pixel corners, lowleft + x step_x + y step_y, with x and y counted from
    1 and y from the bottom row: its pixel (1, 1) is one full step in from the frustum's
    corner. An explicit FRUSTUM fixes both: left and right swapped (the sign of right
    undoes the mirror), and every bound moved out by half a pixel, so that corner x of
    Tachyon's image plane is the centre of cylcast's pixel x - 1. (Without the shift the
    image is offset by half a pixel; with the shift inwards, by a whole pixel.)"""
    forward, right, up, hw, hh = camera_frame(scene)
    w, h = scene["width"], scene["height"]
    left_edge, right_edge = hw + hw / w, -hw + hw / w
    bottom, top = -hh - hh / h, hh - hh / h
    return ("CAMERA\n  PROJECTION PERSPECTIVE\n  ZOOM 1.0\n  ASPECTRATIO 1.0\n  ANTIALIASING 0\n  RAYDEPTH 2\n"
            "  CENTER %s\n  VIEWDIR %s\n  UPDIR %s\n  FRUSTUM %s %s %s %s\nEND_CAMERA\n"
            % (tvec(scene["eye"]), tvec(forward), tvec(up), num(left_edge), num(right_edge), num(bottom), num(top)))


def tvec(v):
    return " ".join(num(c) for c in v)


def tachyon_texture(ambient, diffuse, colour):
    return "TEXTURE AMBIENT %s DIFFUSE %s SPECULAR 0 OPACITY 1 COLOR %s TEXFUNC 0" % (num(ambient), num(diffuse), tvec(colour))


def tachyon_cylinder(b, t, r, tex):
    """FCYLINDER is an open tube: the caps are two RINGs. INNER -1, not 0: Tachyon's
    ring test is strict (d > inner), so 0 would leave a hole at each cap's centre."""
    axis = normalize(sub(t, b))
    return ("FCYLINDER BASE %s APEX %s RAD %s %s\n" % (tvec(b), tvec(t), num(r), tex)
            + "RING CENTER %s NORMAL %s INNER -1 OUTER %s %s\n" % (tvec(b), tvec(axis), num(r), tex)
            + "RING CENTER %s NORMAL %s INNER -1 OUTER %s %s\n" % (tvec(t), tvec(axis), num(r), tex))


def tachyon_ambient_occlusion(scene):
    """Tachyon 0.99's occlusion block, read among the optional shader modes. With it each
    hit adds AMBIENT_COLOR x diffuse x colour x the unoccluded share of SAMPLES rays over the
    hemisphere (1 where nothing occludes), on top of the texture's own AMBIENT term, and
    RESCALE_DIRECT scales the lights. So the scene's ambient goes into AMBIENT_COLOR,
    the textures get AMBIENT 0, and the light stays as it is: cylcast's ambient scaled by
    the unblocked fraction, plus the same Lambert term."""
    a = num(scene["ambient"])
    return ("SHADER_MODE\n  FULL\n  AMBIENT_OCCLUSION\n    AMBIENT_COLOR %s %s %s\n    RESCALE_DIRECT 1\n"
            "    SAMPLES %d\nEND_SHADER_MODE\n" % (a, a, a, scene["ao"]["samples"]))


def write_tachyon(scene, path, id_colours):
    occlusion = bool(scene.get("ao")) and not id_colours
    ambient = 0 if occlusion else scene["ambient"]
    with open(path, "w") as out:
        out.write("BEGIN_SCENE\n  RESOLUTION %d %d\n" % (scene["width"], scene["height"]))
        out.write(tachyon_camera(scene))
        if id_colours:
            out.write("BACKGROUND 0 0 0\n")
        else:
            out.write("BACKGROUND %s\n" % tvec(scene["background"]))
            out.write(tachyon_ambient_occlusion(scene) if occlusion else "")
            out.write("DIRECTIONAL_LIGHT DIRECTION %s COLOR %s\n" % (tvec(scene["light"]), tvec(scene["light_color"])))
        for k, (b, t, r, c) in enumerate(scene["cylinders"]):
            tex = tachyon_texture(1, 0, id_colour(k + 1)) if id_colours else tachyon_texture(ambient, 1, c)
            out.write(tachyon_cylinder(b, t, r, tex))
        out.write("END_SCENE\n")


def tachyon_command(dat_file, out_file, id_image):
    fmt = "PPM48" if id_image else "PNG"
    return ["tachyon", dat_file, "-o", out_file, "-format", fmt, "-numthreads", str(THREADS), "-aasamples", "0"]


# ---- id colours ------------------------------------------------------------------------

def id_colour(ident):
    """The id's three bytes, each at the centre of its bin in a 16-bit channel:
    (256 v + 128) / 65535. Any rounding of the colour to 16 (or 32-bit float) bits moves
    it by less than 1, far from the 128 that would change v = value >> 8."""
    return [(256 * ((ident >> (8 * k)) & 255) + 128) / 65535.0 for k in range(3)]


def decode_ppm16(path):
    """A binary 16-bit PPM (P6, maxval 65535) as a flat list of ids, row by row."""
    with open(path, "rb") as f:
        data = f.read()
    # POV-Ray puts a comment line in the header; Tachyon does not.
    fields = re.match(rb"P6\s+(?:#[^\n]*\n\s*)*(\d+)\s+(\d+)\s+(\d+)\s", data)
    w, h, maxval = (int(x) for x in fields.groups())
    if maxval != 65535:
        raise ValueError("%s: expected a 16-bit PPM, got maxval %d" % (path, maxval))
    samples = struct.unpack(">%dH" % (w * h * 3), data[fields.end():fields.end() + w * h * 6])
    return w, h, [(samples[i] >> 8) | (samples[i + 1] >> 8) << 8 | (samples[i + 2] >> 8) << 16
                  for i in range(0, len(samples), 3)]


# ---- PNG reading (for the id images of cylcast and the Embree program) --------------------

def png_chunks(data):
    pos = 8
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        yield kind, data[pos + 8:pos + 8 + length]
        pos += 12 + length


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def unfilter_row(kind, row, prev, bpp):
    """Undoes one row's PNG filter (RFC 2083, 6.2) in place."""
    n = len(row)
    if kind == 1:
        for i in range(bpp, n):
            row[i] = (row[i] + row[i - bpp]) & 255
    elif kind == 2:
        for i in range(n):
            row[i] = (row[i] + prev[i]) & 255
    elif kind == 3:
        for i in range(n):
            row[i] = (row[i] + ((row[i - bpp] if i >= bpp else 0) + prev[i]) // 2) & 255
    elif kind == 4:
        for i in range(n):
            left = row[i - bpp] if i >= bpp else 0
            upper_left = prev[i - bpp] if i >= bpp else 0
            row[i] = (row[i] + paeth(left, prev[i], upper_left)) & 255


def decode_png_ids(path):
    """An 8-bit RGB PNG id image (k + 1 = r + 256 g + 65536 b) as a flat list of ids."""
    with open(path, "rb") as f:
        data = f.read()
    chunks = list(png_chunks(data))
    w, h, depth, colour_type, _, _, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    if (depth, colour_type, interlace) != (8, 2, 0):
        raise ValueError("%s: expected an 8-bit RGB PNG without interlacing" % path)
    raw = zlib.decompress(b"".join(body for kind, body in chunks if kind == b"IDAT"))
    stride = w * 3
    prev = bytearray(stride)
    ids = []
    for y in range(h):
        start = y * (stride + 1)
        row = bytearray(raw[start + 1:start + 1 + stride])
        unfilter_row(raw[start], row, prev, 3)
        ids.extend(row[i] | row[i + 1] << 8 | row[i + 2] << 16 for i in range(0, stride, 3))
        prev = row
    return w, h, ids


def read_ids(path):
    return decode_ppm16(path) if path.endswith(".ppm") else decode_png_ids(path)


# ---- comparing id images ------------------------------------------------------------------

def uniform_mask(w, h, ids):
    """True where the pixel's 3x3 neighbourhood holds one id only (border pixels: never)."""
    rows = [ids[y * w:(y + 1) * w] for y in range(h)]
    flat = [[False] * w for _ in range(h)]
    for y, r in enumerate(rows):
        flat[y][1:w - 1] = [a == b == c for a, b, c in zip(r, r[1:], r[2:])]
    mask = [False] * (w * h)
    for y in range(1, h - 1):
        up, mid, down = rows[y - 1], rows[y], rows[y + 1]
        fu, fm, fd = flat[y - 1], flat[y], flat[y + 1]
        mask[y * w:(y + 1) * w] = [fu[x] and fm[x] and fd[x] and up[x] == mid[x] == down[x] for x in range(w)]
    return mask


def agreement(reference, other):
    """(interior, agreeing, identical): the pixels away from silhouettes in both images
    (3x3 neighbourhood of one id in each), how many of them name the same cylinder (or
    both the background), and how many pixels of the whole image hold the same id.

    The first ratio is the test: a hole, a missing or an extra cylinder shows there. It
    is blind to a shift of the whole image by up to one pixel, though (the shifted pixel
    still lies inside the same uniform 3x3 block), which is the very mistake a camera
    convention makes. The whole-image ratio catches that: a half-pixel shift moves the
    silhouettes, and every silhouette pixel then differs."""
    (w, h, a), (w2, h2, b) = reference, other
    if (w, h) != (w2, h2):
        raise ValueError("id images differ in size: %dx%d against %dx%d" % (w, h, w2, h2))
    ma, mb = uniform_mask(w, h, a), uniform_mask(w, h, b)
    interior = same = identical = 0
    for x, y, p, q in zip(a, b, ma, mb):
        identical += x == y
        if p and q:
            interior += 1
            same += x == y
    return interior, same, identical


# ---- running and measuring ------------------------------------------------------------------

class Run:
    def __init__(self, tool, wall, rss_mb, log):
        self.tool, self.wall, self.rss_mb, self.log = tool, wall, rss_mb, log
        self.split = {}      # load / build / render / write, in seconds, as the tool reports them
        self.split_note = ""  # how the split was obtained


def measure(tool, cmd, cwd, log_path, env=None):
    """Runs cmd as a child process: wall time around it, and its own peak RSS.

    The peak comes from GNU time (%M: the ru_maxrss that wait4 gives it), not from
    this script's own os.wait4. Linux keeps the high-water mark of the memory a process
    had before exec, and Python starts children with vfork, which shares this script's
    memory: a child of ours would report at least our own peak (300 MB for /bin/true
    after we held 300 MB). time's child is forked from a 1 MB process.
    """
    rss_path = log_path + ".rss"
    with open(log_path, "w") as log:
        start = time.perf_counter()
        child = subprocess.Popen(["/usr/bin/time", "-f", "%M", "-o", rss_path] + cmd, cwd=cwd, stdout=log,
                                 stderr=subprocess.STDOUT, env=env)
        _, status, _ = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    with open(log_path, errors="replace") as f:
        text = f.read()
    if child.returncode != 0:
        raise RuntimeError("%s failed (exit %d): %s\n%s" % (tool, child.returncode, " ".join(cmd), text[-2000:]))
    with open(rss_path) as f:
        peak_kib = int(f.read().split()[-1])
    return Run(tool, wall, peak_kib / 1024.0, text)


STATS_LINE = re.compile(r"stats: load ([\d.]+) ms, build ([\d.]+) ms, render ([\d.]+) ms, write ([\d.]+) ms")


def parse_stats_line(run):
    """The `stats:` line of `cylcast render --stats` and of embree_cylinders."""
    m = STATS_LINE.search(run.log)
    if not m:
        return False
    run.split = dict(zip(("load", "build", "render", "write"), (float(v) / 1000 for v in m.groups())))
    run.split_note = "stats line"
    return True


def parse_cylcast(run):
    if parse_stats_line(run):
        return
    # Without --stats, cylcast's own line gives the renderer's time (Vulkan setup included).
    m = re.search(r"cylinders, .*, ([\d.]+) ms\s*$", run.log, re.M)
    if m:
        run.split = {"render": float(m.group(1)) / 1000}
        run.split_note = "render line"


def pov_seconds(text, label):
    m = re.search(label + r"[^\n]*?\(\s*([\d.]+) seconds\)", text)
    return float(m.group(1)) if m else None


def parse_pov(run):
    """POV-Ray's statistics: Parse Time, Bounding Time, and the Trace Time of the render."""
    split = {"load": pov_seconds(run.log, r"Parse Time:"), "build": pov_seconds(run.log, r"Bounding Time:"),
             "render": pov_seconds(run.log, r"Trace Time:")}
    run.split = {k: v for k, v in split.items() if v is not None}
    run.split_note = "POV-Ray statistics"


def parse_tachyon(run):
    """Tachyon's timers: Scene Parsing, Preprocessing (its grid build), Rendering, Image I/O."""
    labels = {"load": r"Parsing Time:", "build": r"Preprocessing Time:", "render": r"Ray Tracing Time:",
              "write": r"I/O Time:"}
    for key, label in labels.items():
        m = re.search(label + r"\s*([\d.]+)\s*seconds", run.log)
        if m:
            run.split[key] = float(m.group(1))
    run.split_note = "Tachyon timers"


def cylcast_supports_stats(cylcast):
    out = subprocess.run([cylcast, "render", "--help"], capture_output=True, text=True).stdout
    return "--stats" in out


def cylcast_env():
    env = dict(os.environ)
    env["LP_NUM_THREADS"] = str(THREADS)  # lavapipe's rasterizer/compute threads
    return env


def run_tool(tool, ctx, d, scene):
    """One timed run from the scene file to a colour PNG."""
    log = os.path.join(d, tool + ".log")
    if tool in ("vulkan", "cpu"):
        cmd = [ctx.cylcast, "render", "scene.json", "-o", tool + ".png", "--backend", tool]
        cmd += ["--threads", str(THREADS)] if tool == "cpu" else []
        cmd += ["--stats"] if ctx.stats else []
        run = measure(tool, cmd, d, log, cylcast_env())
        parse_cylcast(run)
    elif tool == "pov":
        run = measure(tool, pov_command("scene.pov", "pov.png", scene, False), d, log)
        parse_pov(run)
    elif tool == "tachyon":
        run = measure(tool, tachyon_command("scene.dat", "tachyon.png", False), d, log)
        parse_tachyon(run)
    else:
        run = measure(tool, [ctx.embree, "scene.json", "embree.png", "--threads", str(THREADS)], d, log)
        parse_stats_line(run)
    return run


def id_image(tool, ctx, d, scene):
    """An untimed run that draws ids instead of colours; returns the image's path."""
    log = os.path.join(d, tool + "_id.log")
    if tool in ("vulkan", "cpu"):
        cmd = [ctx.cylcast, "render", "scene.json", "-o", tool + "_id.png", "--aov", "id", "--backend", tool, "--quiet"]
        cmd += ["--threads", str(THREADS)] if tool == "cpu" else []
        measure(tool, cmd, d, log, cylcast_env())
        return os.path.join(d, tool + "_id.png")
    if tool == "pov":
        measure(tool, pov_command("scene_id.pov", "pov_id.ppm", scene, True), d, log)
        return os.path.join(d, "pov_id.ppm")
    if tool == "tachyon":
        measure(tool, tachyon_command("scene_id.dat", "tachyon_id.ppm", True), d, log)
        return os.path.join(d, "tachyon_id.ppm")
    measure(tool, [ctx.embree, "scene.json", "embree_untimed.png", "--id", "embree_id.png", "--threads", str(THREADS)], d, log)
    return os.path.join(d, "embree_id.png")


# ---- the table ---------------------------------------------------------------------------------

def fmt_s(v):
    return "-" if v is None else ("%.3f" % v if v < 10 else "%.1f" % v)


def mrays(run, rays):
    """(camera + shadow rays) / the tool's render time, or its wall time when it gives none."""
    t = run.split.get("render")
    if t is None:
        return "%.3g*" % (rays / run.wall / 1e6)
    return "%.3g" % (rays / t / 1e6) if t > 0 else "-"


def ratio(runs, base, peer):
    if base not in runs or peer == base:
        return "-"
    return "%.2f" % (runs[base].wall / runs[peer].wall)


def print_table(results, tools):
    head = ("%9s %-8s %9s %8s %8s %8s %8s %8s %9s %7s %7s"
            % ("N", "tool", "wall s", "load", "build", "render", "write", "Mrays/s", "peak MB", "vk/x", "cpu/x"))
    print(head)
    print("-" * len(head))
    for n, runs, rays in results:
        for tool in tools:
            if tool not in runs:
                continue
            r = runs[tool]
            s = r.split
            print("%9d %-8s %9s %8s %8s %8s %8s %8s %9.1f %7s %7s"
                  % (n, tool, fmt_s(r.wall), fmt_s(s.get("load")), fmt_s(s.get("build")), fmt_s(s.get("render")),
                     fmt_s(s.get("write")), mrays(r, rays), r.rss_mb, ratio(runs, "vulkan", tool),
                     ratio(runs, "cpu", tool)))


def print_notes(args, ctx):
    split = ("`render --stats`" if ctx.stats else
             "this build has no --stats, so only render, the time of its own output line, Vulkan setup included")
    print(machine_summary(ctx))
    ao = ", %d ambient occlusion samples" % args.ao if args.ao else ""
    print("%dx%d, 1 spp, 1 directional light with shadows%s; times in seconds." % (args.width, args.height, ao))
    print("wall: the whole process, scene file to colour PNG. load / build / render / write: each tool's own")
    print("split. cylcast: %s." % split)
    print("POV-Ray: parse / bounding / trace. Tachyon: parsing / preprocessing / ray tracing / image I/O.")
    print("Embree: its stats line (simdjson DOM load, rtcCommitScene, rays, colour PNG).")
    print("Mrays/s: (camera rays + one shadow ray%s per pixel that hits a cylinder, counted in the reference id"
          % (" and %d occlusion rays" % args.ao if args.ao else ""))
    print("image) / render time, the same count for every tool; * = over wall time. peak MB: the child's peak")
    print("RSS. vk/x, cpu/x: cylcast vulkan's and cpu's wall time over this tool's, from this same run.")
    if args.repeat > 1:
        print("Each tool ran %d times, in rounds of all tools; each row is its fastest run." % args.repeat)
    if args.warm_memory > 0:
        print("%d MiB of memory were touched once before the first run (--warm-memory)." % args.warm_memory)


def machine_summary(ctx):
    cpu = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    mesa = "unknown"
    if shutil.which("vulkaninfo"):
        out = subprocess.run(["vulkaninfo", "--summary"], capture_output=True, text=True).stdout
        m = re.search(r"driverInfo\s*=\s*(.*)", out)
        mesa = m.group(1).strip() if m else mesa
    # The load average says whether other work shared the cores while we measured.
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    return ("machine: %s, %d cores; Vulkan driver: %s; every tool runs on %d threads; load average %s"
            % (cpu, os.cpu_count(), mesa, THREADS, load))


# ---- driver ----------------------------------------------------------------------------------

def parse_args(argv):
    p = argparse.ArgumentParser(description="cylcast against POV-Ray, Tachyon and Embree on random cylinders")
    p.add_argument("--counts", default="1,100,10000,1000000", help="cylinder counts, comma-separated")
    p.add_argument("--width", type=int, default=1920)
    p.add_argument("--height", type=int, default=1080)
    p.add_argument("--quick", action="store_true", help="smoke check: counts 1,100 at 480x270")
    p.add_argument("--tools", help="any of %s (default: all; with --ao, %s)" % (",".join(ALL_TOOLS), ",".join(AO_TOOLS)))
    p.add_argument("--ao", type=int, default=0, metavar="SAMPLES",
                   help="ambient occlusion with SAMPLES rays a hit, reaching across the whole scene: cylcast's "
                        "ambient_occlusion key and Tachyon's AMBIENT_OCCLUSION shader mode (default: off)")
    p.add_argument("--workload", choices=("random", "streamlines"), default="random",
                   help="random: cylinders of random direction; streamlines: tractography-like lines of "
                        "%d short connected segments" % STREAMLINE_STEPS)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--workdir", default=os.path.join(ROOT, "build", "peers"), help="where scenes and images go")
    p.add_argument("--build-dir", default=os.path.join(ROOT, "build"), help="holds cylcast and embree_cylinders")
    p.add_argument("--threshold", type=float, default=0.999,
                   help="least id agreement on pixels away from silhouettes (default 0.999)")
    p.add_argument("--whole-threshold", type=float, default=0.999,
                   help="least id agreement over all pixels, silhouettes included (default 0.999)")
    p.add_argument("--no-check", action="store_true", help="skip the id images and their comparison")
    p.add_argument("--repeat", type=int, default=1,
                   help="rounds of every tool in turn; the table keeps each tool's fastest (default 1)")
    p.add_argument("--warm-memory", type=int, default=4096, metavar="MIB",
                   help="MiB of memory touched once before the runs, so that no tool pays for pages a "
                        "virtual machine's host has not backed yet (default 4096; 0: none)")
    p.add_argument("--cylcast-max-n", type=int, default=1000000,
                   help="largest N that cylcast renders (default 10^6; the peers render every N)")
    args = p.parse_args(argv)
    if args.quick:
        args.counts, args.width, args.height = "1,100", 480, 270
    args.counts = [int(c) for c in args.counts.split(",")]
    if args.repeat < 1:
        p.error("--repeat must be 1 or more, got %d" % args.repeat)
    if args.ao < 0:
        p.error("--ao must be a number of samples, 1 or more, got %d" % args.ao)
    default_tools = AO_TOOLS if args.ao else ALL_TOOLS
    args.tools = [t for t in (args.tools or ",".join(default_tools)).split(",") if t]
    unknown = set(args.tools) - set(ALL_TOOLS)
    if unknown:
        p.error("unknown tools: " + ", ".join(sorted(unknown)))
    no_ao = set(args.tools) - set(AO_TOOLS)
    if args.ao and no_ao:
        p.error("--ao: no ambient occlusion from %s here; use --tools from %s"
                % (", ".join(sorted(no_ao)), ",".join(AO_TOOLS)))
    return args


def prepare_tools(args):
    ctx = argparse.Namespace()
    ctx.cylcast = os.path.join(args.build_dir, "cylcast")
    ctx.embree = os.path.join(args.build_dir, "embree_cylinders")
    needed = {"vulkan": ctx.cylcast, "cpu": ctx.cylcast, "embree": ctx.embree,
              "pov": shutil.which("povray"), "tachyon": shutil.which("tachyon")}
    for tool in args.tools:
        path = needed[tool]
        if not path or not os.access(path, os.X_OK):
            sys.exit("peers.py: %s is missing (%s); build it or drop it with --tools" % (tool, path or "not on PATH"))
    ctx.stats = any(t in args.tools for t in ("vulkan", "cpu")) and cylcast_supports_stats(ctx.cylcast)
    return ctx


def write_scene_files(scene, d, tools):
    write_json(scene, os.path.join(d, "scene.json"))
    if "pov" in tools:
        write_pov(scene, os.path.join(d, "scene.pov"), False)
        write_pov(scene, os.path.join(d, "scene_id.pov"), True)
    if "tachyon" in tools:
        write_tachyon(scene, os.path.join(d, "scene.dat"), False)
        write_tachyon(scene, os.path.join(d, "scene_id.dat"), True)


def check_ids(n, d, tools, ctx, scene, thresholds):
    """Compares every tool's id image with the reference (cylcast's, else Embree's)."""
    paths = {t: id_image(t, ctx, d, scene) for t in tools}
    ref_tool = next(t for t in ("cpu", "vulkan", "embree", "pov", "tachyon") if t in paths)
    ref = read_ids(paths[ref_tool])
    hits = sum(1 for i in ref[2] if i)
    print("  N=%d: reference %s, %.1f%% of pixels hit a cylinder, %d ids visible"
          % (n, ref_tool, 100 * hits / len(ref[2]), len(set(ref[2])) - (0 in ref[2])))
    ok = True
    for tool in tools:
        if tool == ref_tool:
            continue
        interior, same, identical = agreement(ref, read_ids(paths[tool]))
        inner = same / interior if interior else 0.0
        whole = identical / len(ref[2])
        good = inner >= thresholds[0] and whole >= thresholds[1]
        ok &= good
        print("  N=%d: %-8s agrees with %s on %7.3f%% of %d pixels away from silhouettes (%d differ), "
              "%7.3f%% of all (%d differ)%s" % (n, tool, ref_tool, 100 * inner, interior, interior - same, 100 * whole,
                                                len(ref[2]) - identical, "" if good else "   BELOW THRESHOLD"))
    return ok, hits


def main(argv):
    try:
        return bench(parse_args(argv))
    except (RuntimeError, ValueError, OSError) as e:
        print("peers.py: %s" % e, file=sys.stderr)
        return 2


def bench_count(n, args, ctx):
    """Every tool on the scene of n cylinders: (runs by tool, rays per frame, ids agree)."""
    name = "N%d_%dx%d" % (n, args.width, args.height) + ("" if args.workload == "random" else "_" + args.workload)
    name += "_ao%d" % args.ao if args.ao else ""
    d = os.path.join(args.workdir, name)
    os.makedirs(d, exist_ok=True)
    scene = make_scene(n, args.width, args.height, args.seed, args.workload)
    if args.ao:
        add_ambient_occlusion(scene, args.ao)
        print("  N=%d: %d ambient occlusion samples, distance %s" % (n, args.ao, num(scene["ao"]["distance"])))
    tools = [t for t in args.tools if n <= args.cylcast_max_n or t not in ("vulkan", "cpu")]
    write_scene_files(scene, d, tools)
    if tools != args.tools:
        print("  N=%d: cylcast skipped (N > --cylcast-max-n %d)" % (n, args.cylcast_max_n))
    runs = {}
    # Rounds of every tool in turn, each tool's fastest run kept: a spell of noise then
    # falls on all of them rather than on the one that happened to run in it.
    for _ in range(args.repeat):
        for tool in tools:
            run = run_tool(tool, ctx, d, scene)
            print("  N=%d %s: %.3f s" % (n, tool, run.wall))
            if tool not in runs or run.wall < runs[tool].wall:
                runs[tool] = run
    ok, hits = True, args.width * args.height  # without the check: every pixel, an upper bound
    if not args.no_check:
        ok, hits = check_ids(n, d, tools, ctx, scene, (args.threshold, args.whole_threshold))
    # One light: one shadow ray per hit pixel, and the occlusion rays.
    return runs, args.width * args.height + hits * (1 + args.ao), ok


def available_mib():
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) // 1024
    return 0


def warm_memory(mib):
    """Touches `mib` MiB once, a byte a page, and gives it back.

    On a virtual machine the host may back a guest page only when the guest first
    touches it: here 256 MB written for the first time took 529 ms, and 23 ms once the
    guest had used and freed those pages before. Whichever tool ran first on fresh
    pages would pay for it, so every tool starts on pages the guest has used."""
    mib = min(mib, available_mib() // 2)  # never a reason to swap
    if mib <= 0:
        return
    page = mmap.PAGESIZE
    with mmap.mmap(-1, mib << 20) as m:
        for offset in range(0, mib << 20, page):
            m[offset] = 1


def bench(args):
    ctx = prepare_tools(args)
    warm_memory(args.warm_memory)
    sys.stdout.reconfigure(line_buffering=True)
    ao = ", %d ambient occlusion samples" % args.ao if args.ao else ""
    print("bench/peers.py: %s scenes, %dx%d, 1 spp, 1 directional light, shadows on%s; N = %s; tools %s"
          % (args.workload, args.width, args.height, ao, ", ".join(map(str, args.counts)), ", ".join(args.tools)))
    print(machine_summary(ctx))
    results, all_ok = [], True
    for n in args.counts:
        runs, rays, ok = bench_count(n, args, ctx)
        results.append((n, runs, rays))
        all_ok &= ok
    print()
    print_notes(args, ctx)
    print_table(results, args.tools)
    if not all_ok:
        print("peers.py: an id image disagrees with the reference beyond the threshold", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
