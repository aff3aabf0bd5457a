"""What the MPI tests share: running cylcast and cylcast-mpi, the scenes they render,
and the files a run leaves. ctest gives the binaries and Open MPI's settings
(OMPI_ALLOW_RUN_AS_ROOT..., tests/CMakeLists.txt) in the environment."""
import json
import os
import pathlib
import random
import subprocess

CYLCAST = os.environ["CYLCAST_BINARY"]
CYLCAST_MPI = os.environ["CYLCAST_MPI_BINARY"]
MPIRUN = os.environ.get("MPIEXEC", "mpirun")
# --bind-to none: Open MPI pins each rank to one core otherwise, even at -np 1.
MPIRUN_FLAGS = ["--oversubscribe", "--bind-to", "none"]
TIMEOUT = 120


def scene_file(folder, cylinders=150, seed=3, **settings):
    """Random cylinders, the first ten listed again at the end (the same cylinder at
    two indices: the lower one wins), and `settings` as the scene file's keys."""
    rng = random.Random(seed)
    items = []
    for _ in range(cylinders):
        base = [rng.uniform(-3, 3) for _ in range(3)]
        top = [b + rng.uniform(-1.5, 1.5) for b in base]
        items.append({"base": base, "top": top, "radius": rng.uniform(0.05, 0.4),
                      "color": [rng.uniform(0, 1) for _ in range(3)], "caps": rng.random() < 0.7})
    items += [dict(c, color=[1, 0, 1]) for c in items[:10]]
    path = pathlib.Path(folder) / "scene.json"
    path.write_text(json.dumps({"version": 1, **settings, "cylinders": items}))
    return str(path)


def run(command, timeout=TIMEOUT):
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def mpirun(ranks, args):
    """`mpirun -np RANKS cylcast-mpi ARGS`; ARGS a list, or a list of lists, one a rank (MPMD)."""
    if args and isinstance(args[0], list):
        command = [MPIRUN, *MPIRUN_FLAGS]
        for i, rank_args in enumerate(args):
            command += [*([":"] if i else []), "-np", "1", CYLCAST_MPI, *rank_args]
        return command
    return [MPIRUN, *MPIRUN_FLAGS, "-np", str(ranks), CYLCAST_MPI, *args]


def leftovers(folder):
    """Temporary files (.NAME.XXXXXX) left in `folder`."""
    return sorted(p.name for p in pathlib.Path(folder).iterdir() if p.name.startswith("."))


def whole_png(path):
    data = pathlib.Path(path).read_bytes()
    return data.startswith(b"\x89PNG\r\n\x1a\n") and data.endswith(b"IEND\xaeB`\x82")


def our_lines(stderr):
    """The lines cylcast-mpi printed (mpirun adds its own summary of a failed job)."""
    return [line for line in stderr.splitlines() if line.startswith("cylcast-mpi:")]
