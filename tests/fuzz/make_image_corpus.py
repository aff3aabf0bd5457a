#!/usr/bin/env python3
"""Writes tests/fuzz/image_corpus/: small valid PNG and PFM files for image_fuzz to
start from. What cylcast writes (colour, id, depth and transparent PNGs; grey and RGB
PFMs, at a few sizes), rendered by the cylcast binary given; and what other programs
write that cylcast does not, written here: grey with alpha, palettes (with tRNS too),
16-bit samples, 1-, 2- and 4-bit depths, Adam7 interlacing, several IDAT chunks, and
PFMs of the other byte order (a positive scale), which the reader refuses.

Usage: tests/fuzz/make_image_corpus.py BUILD/cylcast
"""
import os
import struct
import subprocess
import sys
import tempfile
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "image_corpus")

SCENE = """{"camera": {"eye": [0, 0, 6], "target": [0, 0, 0]}, %s
  "lights": [{"direction": [-1, -1, -1]}],
  "cylinders": [{"base": [0, -1, 0], "top": [0, 1, 0], "radius": 0.8, "color": [0.9, 0.3, 0.1]}]}"""


def rendered(cylcast):
    with tempfile.TemporaryDirectory() as tmp:
        scenes = {}
        for name, extra in (("opaque", ""), ("transparent", '"background": "transparent",')):
            scenes[name] = os.path.join(tmp, name + ".json")
            with open(scenes[name], "w") as f:
                f.write(SCENE % extra)
        runs = []
        for w, h in ((1, 1), (3, 2), (16, 12), (31, 7)):
            for aov in ("color", "id", "depth"):
                runs.append(("opaque", aov, f"{aov}_{w}x{h}.png", w, h))
            runs.append(("transparent", "color", f"alpha_{w}x{h}.png", w, h))
        for w, h in ((1, 1), (3, 2), (9, 5)):
            for aov in ("color", "depth"):
                runs.append(("opaque", aov, f"{aov}_{w}x{h}.pfm", w, h))
        for scene, aov, name, w, h in runs:
            subprocess.run([cylcast, "render", scenes[scene], "-o", os.path.join(OUT, name), "--aov", aov,
                            "--width", str(w), "--height", str(h), "--backend", "cpu", "--quiet"], check=True)


def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png(name, width, height, color_type, depth, rows, palette=None, transparency=None, interlaced=False, split=1):
    """rows: the filtered scanlines (each with its filter byte), already in pass order if interlaced."""
    data = zlib.compress(b"".join(rows), 9)
    parts = [data[i * len(data) // split:(i + 1) * len(data) // split] for i in range(split)]
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0,
                                                               1 if interlaced else 0))
    if palette is not None:
        out += chunk(b"PLTE", palette)
    if transparency is not None:
        out += chunk(b"tRNS", transparency)
    out += b"".join(chunk(b"IDAT", p) for p in parts) + chunk(b"IEND", b"")
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(out)


def packed(values, depth):
    """One row of samples of `depth` bits, packed as PNG packs them."""
    if depth == 8:
        return bytes(values)
    if depth == 16:
        return b"".join(struct.pack(">H", v) for v in values)
    bits = "".join(format(v, "0%db" % depth) for v in values)
    bits += "0" * (-len(bits) % 8)
    return bytes(int(bits[i:i + 8], 2) for i in range(0, len(bits), 8))


def rows_of(width, height, samples, depth, value, filter_type=0):
    return [bytes([filter_type]) + packed([value(x, y, s) for x in range(width) for s in range(samples)], depth)
            for y in range(height)]


def others():
    png("grey_alpha_5x3.png", 5, 3, 4, 8, rows_of(5, 3, 2, 8, lambda x, y, s: (x * 50 + y * 7 + s * 100) % 256))
    png("rgb16_4x3.png", 4, 3, 2, 16, rows_of(4, 3, 3, 16, lambda x, y, s: (x * 9000 + y * 700 + s * 20000) % 65536))
    png("rgba16_2x2.png", 2, 2, 6, 16, rows_of(2, 2, 4, 16, lambda x, y, s: (x + 1) * (y + 2) * (s + 3) * 997))
    palette = bytes([0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 255])
    for depth in (1, 2, 4, 8):
        png(f"palette{depth}_9x4.png", 9, 4, 3, depth, rows_of(9, 4, 1, depth, lambda x, y, s: (x + y) % 2),
            palette)
    png("palette_trns_6x2.png", 6, 2, 3, 8, rows_of(6, 2, 1, 8, lambda x, y, s: (x + y) % 4), palette, bytes([0, 128]))
    for depth in (1, 2, 4):
        png(f"grey{depth}_13x3.png", 13, 3, 0, depth, rows_of(13, 3, 1, depth, lambda x, y, s: (x * y) % (1 << depth)))
    png("grey_trns_3x3.png", 3, 3, 0, 8, rows_of(3, 3, 1, 8, lambda x, y, s: x * 80), transparency=bytes([0, 80]))
    # Each filter type once, and the image data in three chunks.
    filtered = [row for f in range(5) for row in rows_of(7, 1, 3, 8, lambda x, y, s: x * 30 + s, f)]
    png("filters_split_7x5.png", 7, 5, 2, 8, filtered, split=3)
    # Adam7: each pass's rows, from the pixels the pass holds, filter 0.
    width, height = 10, 9
    passes = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2))
    rows = []
    for x0, y0, dx, dy in passes:
        xs = range(x0, width, dx)
        for y in range(y0, height, dy):
            if len(xs):
                rows.append(b"\0" + bytes(v for x in xs for v in ((x * 25) % 256, (y * 28) % 256, 128)))
    png("interlaced_10x9.png", width, height, 2, 8, rows, interlaced=True)


def big_endian_pfms():
    for name in ("color_3x2.pfm", "depth_9x5.pfm"):
        with open(os.path.join(OUT, name), "rb") as f:
            data = f.read()
        magic, size, scale, pixels = data.split(b"\n", 3)
        floats = struct.unpack("<%df" % (len(pixels) // 4), pixels)
        with open(os.path.join(OUT, "big_endian_" + name), "wb") as f:
            f.write(magic + b"\n" + size + b"\n1.0\n" + struct.pack(">%df" % len(floats), *floats))


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    rendered(sys.argv[1])
    others()
    big_endian_pfms()
