#!/usr/bin/python3
"""Convert a NEURON morphology (a .hoc or .nrn file) to an SWC file.

The file is run by NEURON itself (Debian's python3-neuron), so any hoc it holds works:
pyramid.nrn, for instance, reads its own 3-D points with fscan() as it is loaded. Every
section's 3-D points are then written as SWC samples, following the INCF specification:

    index type x y z radius parent

with radius = diam / 2, in micrometres as NEURON keeps them. A section's first sample
links to the point of its parent section nearest (by arc length) to where it is
connected; the other samples of a section link to the one before. Sections that have
no 3-D points (a model given by L and diam only) get them from h.define_shape().

Usage:
    /usr/bin/python3 scripts/neuron_to_swc.py /usr/share/nrn/demo/pyramid.nrn -o pyramid.swc

Checks made before writing (a failure exits with status 1, nothing written): every
parent index names an earlier sample, and the file has exactly one root (use
--allow-several-roots for a file of several trees). A summary goes to stderr.
"""

import argparse
import math
import os
import sys

# SWC structure types (INCF / NeuroMorpho.Org).
SOMA, AXON, BASAL, APICAL = 1, 2, 3, 4

# Name fragments, lower case, that mark an axonal section. Stylized models split the
# axon into hillock, initial segment, myelin and nodes (dend3.nrn does).
AXON_WORDS = ("axon", "hillock", "iseg", "ais", "myelin", "node")


def section_type(name):
    """The SWC type for a section, told by its name."""
    lower = name.lower()
    if "soma" in lower:
        return SOMA
    if any(word in lower for word in AXON_WORDS):
        return AXON
    if "apic" in lower:
        return APICAL
    # dend, dendrite, or any other name: a (basal) dendrite.
    return BASAL


def load_morphology(h, path):
    """Run the hoc file through NEURON, from its own folder so relative names work."""
    # stdrun.hoc (which loads stdlib.hoc) defines procedures that model files call
    # while they load, such as set_ra() in dend3.nrn.
    h.load_file("stdrun.hoc")
    folder, base = os.path.split(os.path.abspath(path))
    here = os.getcwd()
    os.chdir(folder)
    try:
        ok = h.load_file(base)
    finally:
        os.chdir(here)
    if not ok:
        sys.exit(f"neuron_to_swc: NEURON could not load {path}")
    # Give 3-D points to sections that have none (no effect on those that do).
    h.define_shape()


def section_points(h, sec):
    """A section's 3-D points as (x, y, z, radius, arc length) tuples, from its 0 end."""
    return [
        (h.x3d(i, sec=sec), h.y3d(i, sec=sec), h.z3d(i, sec=sec),
         h.diam3d(i, sec=sec) / 2.0, h.arc3d(i, sec=sec))
        for i in range(int(h.n3d(sec=sec)))
    ]


def convert(h):
    """Walk the sections, parents before children; return SWC rows and counts."""
    all_sections = list(h.allsec())
    # Roots: sections with no parent. Somata first, so a cell's soma is sample 1.
    roots = [s for s in all_sections if not h.SectionRef(sec=s).has_parent()]
    roots.sort(key=lambda s: section_type(s.name()) != SOMA)

    rows = []            # (index, type, x, y, z, radius, parent)
    point_index = {}     # section name -> [SWC index of each of its 3-D points]
    dropped = 0          # children's first points lying on their parent's point

    stack = list(reversed(roots))
    while stack:  # depth first, without recursion: deep trees are fine
        sec = stack.pop()
        name = sec.name()
        kind = section_type(name)
        points = section_points(h, sec)
        ref = h.SectionRef(sec=sec)

        # The parent's sample this section hangs from. NEURON connects the child's
        # end orientation() (0 or 1) to location parentseg().x along the parent.
        parent_index = -1
        parent_point = None
        if ref.has_parent():
            parent = ref.parent
            at = sec.parentseg().x * parent.L  # arc length along the parent
            parent_pts = section_points(h, parent)
            nearest = min(range(len(parent_pts)), key=lambda i: abs(parent_pts[i][4] - at))
            parent_index = point_index[parent.name()][nearest]
            parent_point = parent_pts[nearest][:3]
        if sec.orientation() == 1.0:
            points.reverse()  # connected at its 1 end: walk from that end

        indices = []
        previous = parent_index
        for i, (x, y, z, radius, _arc) in enumerate(points):
            # A child's first point usually repeats its parent's point: the SWC
            # sample would make a link of zero length. Reuse the parent's sample.
            if i == 0 and parent_point is not None and \
                    math.dist((x, y, z), parent_point) < 1e-6:
                indices.append(parent_index)
                dropped += 1
                continue
            index = len(rows) + 1
            rows.append((index, kind, x, y, z, radius, previous))
            indices.append(index)
            previous = index
        if sec.orientation() == 1.0:
            indices.reverse()  # back to NEURON's order, matching section_points()
        point_index[name] = indices

        # Children go on the stack in reverse, so they are written in NEURON's order.
        stack.extend(reversed([ref.child[i] for i in range(int(ref.nchild()))]))

    return rows, len(all_sections), len(roots), dropped


def check(rows, allow_several_roots):
    """Every parent an earlier sample, and one root: the problems found, as text."""
    problems = []
    seen = set()
    roots = 0
    for index, _kind, *_xyz_r, parent in rows:
        if parent == -1:
            roots += 1
        elif parent not in seen:
            problems.append(f"sample {index}: parent {parent} is not an earlier sample")
        seen.add(index)
    if roots == 0:
        problems.append("no root")
    elif roots > 1 and not allow_several_roots:
        problems.append(f"{roots} roots (use --allow-several-roots for several trees)")
    return problems, roots


def main():
    parser = argparse.ArgumentParser(description="Convert a NEURON morphology to SWC.")
    parser.add_argument("source", help="the .hoc or .nrn file NEURON loads")
    parser.add_argument("-o", "--output", required=True, help="the SWC file to write")
    parser.add_argument("--allow-several-roots", action="store_true",
                        help="accept a file of several unconnected trees")
    args = parser.parse_args()

    # No windows: NEURON would otherwise look for an X display.
    os.environ.setdefault("NEURON_MODULE_OPTIONS", "-nogui")
    try:
        from neuron import h  # imported here so --help works without NEURON
    except ImportError:
        sys.exit("neuron_to_swc: no neuron module for this Python: install Debian's "
                 "python3-neuron and run the script with /usr/bin/python3")

    load_morphology(h, args.source)
    rows, sections, _root_sections, dropped = convert(h)
    problems, roots = check(rows, args.allow_several_roots)
    if not rows:
        problems.append("no 3-D points at all")
    if problems:
        for problem in problems:
            print(f"neuron_to_swc: {problem}", file=sys.stderr)
        sys.exit(1)

    counts = {}
    for row in rows:
        counts[row[1]] = counts.get(row[1], 0) + 1
    with open(args.output, "w", encoding="ascii") as out:
        out.write(f"# Source: {os.path.abspath(args.source)}\n")
        out.write("# Converted to SWC by cylcast's scripts/neuron_to_swc.py, "
                  "from the 3-D points NEURON holds after loading it.\n")
        out.write(f"# {sections} sections, {len(rows)} samples; units: micrometres\n")
        out.write("# index type x y z radius parent\n")
        for index, kind, x, y, z, radius, parent in rows:
            out.write(f"{index} {kind} {x:.7g} {y:.7g} {z:.7g} {radius:.7g} {parent}\n")

    names = {SOMA: "soma", AXON: "axon", BASAL: "dendrite", APICAL: "apical"}
    by_type = ", ".join(f"{counts[k]} {names[k]}" for k in sorted(counts))
    print(f"neuron_to_swc: {args.output}: {len(rows)} samples ({by_type}) from "
          f"{sections} sections; {roots} root; every parent exists; "
          f"{dropped} branch points shared with the parent's sample",
          file=sys.stderr)


if __name__ == "__main__":
    main()
