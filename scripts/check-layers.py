#!/usr/bin/env python3
"""The layers of src/ point down: checks every #include "..." of src/ and python/
against the folders each folder may include, and prints the include graph.

    scripts/check-layers.py          check; exit 1 naming every include that breaks a rule
    scripts/check-layers.py --graph  also print each folder's includes, with counts

The order is the data flow (docs/how-it-works.md): file -> scene -> BVH -> backend ->
frame -> image -> file. A folder may include itself and the folders listed for it,
nothing else; include/cylcast/ (the public API) is "cylcast". The command line and
the Python module are clients of the public API alone; so is the MPI front end
(src/mpi/), which shares the command line's render flags (src/cli/render_options.h).
"""
import collections
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent

ALLOWED = {
    "util": set(),
    "kernel": set(),
    "scene": {"util"},
    "import": {"scene", "util"},
    "accel": {"kernel", "util"},
    "frame": {"kernel", "util"},
    "image": {"frame", "kernel", "util"},
    "render": {"frame", "accel", "kernel", "scene", "util"},
    "cpu": {"render", "frame", "accel", "kernel", "scene", "util"},
    "vulkan": {"render", "frame", "accel", "kernel", "scene", "util"},
    "split": {"cylcast", "render", "frame", "accel", "kernel", "scene", "util"},
    "session": {"cylcast", "split", "cpu", "vulkan", "render", "image", "frame", "import", "accel", "kernel", "scene",
                "util"},
    "api": {"cylcast", "session", "split", "cpu", "vulkan", "render", "image", "frame", "import", "accel", "kernel",
            "scene", "util"},
    "cli": {"cylcast"},
    "mpi": {"cylcast", "cli"},
    "python": {"cylcast"},
    "cylcast": set(),
}

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)
SOURCES = ("*.h", "*.cpp", "*.comp")


def folder_of(path):
    rel = path.relative_to(ROOT)
    if rel.parts[0] == "src":
        return rel.parts[1]
    if rel.parts[0] == "include":
        return "cylcast"
    return rel.parts[0]  # python/


def target_of(name):
    head = name.split("/", 1)[0]
    if "/" not in name:
        return None  # a generated header (render_comp_spv.h) or a local one
    return head


def files():
    for top in ("src", "include", "python"):
        for pattern in SOURCES:
            yield from (ROOT / top).rglob(pattern)


def main():
    edges = collections.Counter()
    broken = []
    for path in sorted(set(files())):
        here = folder_of(path)
        for name in INCLUDE.findall(path.read_text(errors="replace")):
            there = target_of(name)
            if there is None or there == here:
                continue
            edges[(here, there)] += 1
            if there not in ALLOWED.get(here, set()):
                broken.append(f"{path.relative_to(ROOT)}: includes \"{name}\" ({here} may include: "
                              f"{', '.join(sorted(ALLOWED.get(here, set()))) or 'nothing outside itself'})")
    if "--graph" in sys.argv[1:]:
        for here in sorted({a for a, _ in edges}):
            out = ", ".join(f"{b} ({n})" for (a, b), n in sorted(edges.items()) if a == here)
            print(f"{here:8} -> {out}")
    broken += cli11_outside_the_executable()
    for line in broken:
        print(line, file=sys.stderr)
    if broken:
        print(f"check-layers: {len(broken)} include(s) break the layers", file=sys.stderr)
        return 1
    return 0


def cli11_outside_the_executable():
    """CLI11 is the command line's: no library links it (programs of their own may)."""
    wrong = []
    for cmake in [ROOT / "CMakeLists.txt", *sorted((ROOT / "cmake").glob("*.cmake")), ROOT / "python" / "CMakeLists.txt"]:
        text = cmake.read_text()
        libraries = set(re.findall(r"add_library\((\S+)", text)) | set(re.findall(r"pybind11_add_module\((\S+)", text))
        for match in re.finditer(r"target_link_libraries\((\S+)([^)]*)\)", text):
            if "CLI11" in match.group(2) and match.group(1) in libraries:
                wrong.append(f"{cmake.relative_to(ROOT)}: the library {match.group(1)} links CLI11, "
                             "which only the command line may")
    return wrong


if __name__ == "__main__":
    sys.exit(main())
