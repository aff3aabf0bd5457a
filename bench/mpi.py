#!/usr/bin/python3
"""cylcast-mpi's splits at P = 1 and 2 ranks, one thread a rank: the whole time, each
rank's peak memory and the bytes each rank sends a frame (both from --stats), on a
turntable of bench/memory.py's random scene. The target (issue 19): the frames split of
a 16-frame turntable of 10^5 cylinders at P = 2 in at most 0.55x the time at P = 1.

    bench/mpi.py                          # 10^5 cylinders, 16 frames of 1280x720
    bench/mpi.py --cylinders 10000 --frames 4 --width 320 --height 180   # quick

Python 3 standard library only; needs build/cylcast-mpi (-DCYLCAST_MPI=ON) and mpirun.
As root, set OMPI_ALLOW_RUN_AS_ROOT=1 and OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1.
"""

import argparse
import importlib.util
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
spec = importlib.util.spec_from_file_location("memory", os.path.join(ROOT, "bench", "memory.py"))
memory = importlib.util.module_from_spec(spec)
spec.loader.exec_module(memory)

PEAK = re.compile(r"^(?:rank (\d+): )?stats: .* peak (\d+) MB", re.MULTILINE)  # one rank: as cylcast
SENT = re.compile(r"^rank (\d+): sent (\d+) bytes", re.MULTILINE)


def run(args, ranks, split, scene, out):
    # --bind-to none: Open MPI pins each rank to one core otherwise.
    cmd = [args.mpirun, "--bind-to", "none", "-np", str(ranks), args.cylcast_mpi, "render", scene, "-o",
           os.path.join(out, "f_%02d.png"), "--frames", str(args.frames), "--width", str(args.width), "--height",
           str(args.height), "--backend", "cpu", "--threads", "1", "--split", split, "--quiet", "--stats"]
    start = time.monotonic()
    cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.monotonic() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_seconds = after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime
    if done.returncode != 0:
        raise RuntimeError("%s failed (exit %d): %s" % (" ".join(cmd), done.returncode, done.stderr[-2000:]))
    peaks = {int(r or 0): int(mb) for r, mb in PEAK.findall(done.stderr)}
    sent = {int(r): int(b) for r, b in SENT.findall(done.stderr)} or {0: 0}
    return seconds, cpu_seconds, [peaks[r] for r in range(ranks)], [sent[r] / args.frames for r in range(ranks)]


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cylinders", type=int, default=100000)
    parser.add_argument("--frames", type=int, default=16)
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--repeat", type=int, default=1,
                        help="rounds of every run in turn; each row is its fastest, so that a spell of load from "
                             "other programs falls on all runs rather than on one")
    parser.add_argument("--cylcast-mpi", default=os.path.join(ROOT, "build", "cylcast-mpi"))
    parser.add_argument("--mpirun", default="mpirun")
    parser.add_argument("--workdir", default=os.path.join(tempfile.gettempdir(), "cylcast_mpi_bench"))
    args = parser.parse_args(argv)
    os.makedirs(args.workdir, exist_ok=True)
    scene = os.path.join(args.workdir, "N%d.json" % args.cylinders)
    if not os.path.exists(scene):
        memory.write_scene(args.cylinders, scene)
    print("%d-frame turntable of %d cylinders at %dx%d, cpu backend, one thread a rank"
          % (args.frames, args.cylinders, args.width, args.height))
    print("| split | P | time (s) | vs P = 1 | CPU (s), all ranks | peak MB by rank | bytes sent a frame by rank |")
    print("|---|---|---|---|---|---|---|")
    runs = [(split, ranks) for split in ("frames", "rows") for ranks in (1, 2)]
    best = {}
    for _ in range(args.repeat):
        for split, ranks in runs:
            out = tempfile.mkdtemp(dir=args.workdir)
            result = run(args, ranks, split, scene, out)
            shutil.rmtree(out)
            if (split, ranks) not in best or result[0] < best[split, ranks][0]:
                best[split, ranks] = result
    for split, ranks in runs:
        seconds, cpu, peaks, sent = best[split, ranks]
        print("| %s | %d | %.2f | %.2fx | %.1f | %s | %s |" % (split, ranks, seconds, seconds / best[split, 1][0], cpu,
                                                               ", ".join(str(p) for p in peaks),
                                                               ", ".join("%.0f" % s for s in sent)))
    print("| scene: see below | | | | | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
