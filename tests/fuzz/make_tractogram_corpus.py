#!/usr/bin/python3
"""Writes the scene fuzzer's tractogram seeds into tests/fuzz/corpus: a first byte of 8
(.tck) or 9 (.trk), as scene_fuzz.cpp's kReaders number them, then a small file."""
import math
import os
import struct

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
NAN, INF = math.nan, math.inf


def tck(triplets, datatype="Float32LE", extra=""):
    order = ">" if datatype.endswith("BE") else "<"
    code = "d" if datatype.startswith("Float64") else "f"
    start = f"mrtrix tracks\ndatatype: {datatype}\n{extra}file: . "
    offset = len(start) + 2 + 5
    head = f"{start}{offset}\nEND\n".encode()
    assert len(head) == offset
    return head + b"".join(struct.pack(order + "3" + code, *t) for t in triplets)


def trk(lines, big=False, scalars=0, properties=0, order="RAS", count=None):
    e = ">" if big else "<"
    h = bytearray(1000)
    h[0:6] = b"TRACK\0"
    h[6:12] = struct.pack(e + "3h", 20, 20, 20)
    h[12:24] = struct.pack(e + "3f", 1.5, 1.5, 2.0)
    h[36:38] = struct.pack(e + "h", scalars)
    h[238:240] = struct.pack(e + "h", properties)
    h[440:504] = struct.pack(e + "16f", 1.5, 0, 0, -10, 0, 1.5, 0, -10, 0, 0, 2, -5, 0, 0, 0, 1)
    h[948:951] = order.encode()
    h[988:992] = struct.pack(e + "i", len(lines) if count is None else count)
    h[992:996] = struct.pack(e + "i", 2)
    h[996:1000] = struct.pack(e + "i", 1000)
    body = b""
    for line in lines:
        body += struct.pack(e + "i", len(line))
        for p in line:
            body += struct.pack(e + "3f", *p) + struct.pack(e + "f", 0.5) * scalars
        body += struct.pack(e + "f", 7) * properties
    return bytes(h) + body


def main():
    arc = [(0, 0, 0), (1, 2, 0), (3, 3, 1), (3, 3, 1), (5, 2, 2)]
    end_line, end_file = (NAN, NAN, NAN), (INF, INF, INF)
    seeds = {
        "tck_two_lines": tck(arc + [end_line, (9, 9, 9), end_line, end_file], extra="count: 2\n"),
        "tck_float64_be": tck(arc + [end_line, end_file], "Float64BE"),
        "tck_float32_be": tck(arc + [end_line, end_file], "Float32BE"),
        "tck_empty": tck([end_file], extra="count: 0\n"),
        "tck_no_end": tck(arc),
        "trk_two_lines": trk([arc, [(4, 4, 4)]]),
        "trk_big_scalars": trk([arc, arc[::-1]], big=True, scalars=2, properties=1),
        "trk_las_unknown_count": trk([arc], order="LAS", count=0),
    }
    for name, data in seeds.items():
        reader = 8 if name.startswith("tck") else 9
        with open(os.path.join(HERE, name + ".bin"), "wb") as f:
            f.write(bytes([reader]) + data)


if __name__ == "__main__":
    main()
