#!/usr/bin/python3
"""A share's peak memory against the whole file's.

A rank of `--split scene` reads only its share of the cylinders (LoadOptions::share):
a scene file streamed in windows, an HDF5 table by hyperslab. For N cylinders (10^6 by
default) this writes bench/memory.py's random scene as JSON and, with `cylcast
convert`, as an HDF5 table, then loads each whole and as share 0 of 4 in a process of
its own (build/cylcast_share_bench) and prints the cylinders kept, the load's seconds
and the process's peak resident memory, and the share's peak over the whole's.

    bench/share_memory.py                  # N = 10^6, in /tmp
    bench/share_memory.py --count 100000 --dir /scratch

Python 3 standard library only.
"""

import argparse
import importlib.util
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec = importlib.util.spec_from_file_location("memory", os.path.join(ROOT, "bench", "memory.py"))
memory = importlib.util.module_from_spec(spec)
spec.loader.exec_module(memory)


def load(bench, path, index, count):
    out = subprocess.run([bench, path, str(index), str(count)], check=True, capture_output=True, text=True).stdout
    fields = out.split()
    return dict(zip(fields[0::2], fields[1::2]))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--count", type=int, default=1000000)
    parser.add_argument("--shares", type=int, default=4)
    parser.add_argument("--dir", default="/tmp")
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    args = parser.parse_args()
    json_path = os.path.join(args.dir, "cylcast_share_%d.json" % args.count)
    h5_path = os.path.join(args.dir, "cylcast_share_%d.h5" % args.count)
    if not os.path.exists(json_path):
        memory.write_scene(args.count, json_path)
    if not os.path.exists(h5_path):
        subprocess.run([os.path.join(args.build, "cylcast"), "convert", json_path, "-o", h5_path], check=True,
                       stdout=subprocess.DEVNULL)
    bench = os.path.join(args.build, "cylcast_share_bench")
    print("| file | MB | read | cylinders | seconds | peak MB | share / whole |")
    print("|---|---|---|---|---|---|---|")
    for path in (json_path, h5_path):
        whole = load(bench, path, 0, 1)
        share = load(bench, path, 0, args.shares)
        size = os.path.getsize(path) / 1e6
        for name, r in (("whole", whole), ("share 0 of %d" % args.shares, share)):
            ratio = float(r["peak_mb"]) / float(whole["peak_mb"])
            print("| %s | %.0f | %s | %s | %s | %s | %.2f |" % (os.path.basename(path), size, name, r["cylinders"],
                                                              r["seconds"], r["peak_mb"], ratio))


main()
