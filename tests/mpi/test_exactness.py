"""cylcast-mpi's frames and rows splits against `cylcast render`'s bytes: every rank
count from 1 to 4 on both backends, on a scene with duplicate cylinders, 4 samples a
pixel, fog, a transparent background and an outline."""
import pathlib

import pytest

from mpi_run import CYLCAST, mpirun, run, scene_file, leftovers

FLAGS = {
    # A 5-frame turntable, each frame written by the rank dealt it.
    "frames": ["--frames", "5", "--orbit", "150"],
    # One image cut into 16 bands of 3 rows, dealt to the ranks and encoded by rank 0.
    "rows": ["--band-rows", "3"],
}
OUTPUT = {"frames": "frame_%02d.png", "rows": "image.png"}


def files(folder, split):
    pattern = OUTPUT[split]
    names = [pattern % k for k in range(5)] if "%" in pattern else [pattern]
    return {name: (pathlib.Path(folder) / name).read_bytes() for name in names}


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scene")
    return scene_file(folder, image={"width": 40, "height": 48, "spp": 4}, background="transparent", fog=True)


@pytest.fixture(scope="module")
def reference(scene, tmp_path_factory):
    """`cylcast render`'s files, by split and backend."""
    made = {}
    for split in FLAGS:
        for backend in ("cpu", "vulkan"):
            folder = tmp_path_factory.mktemp(f"{split}_{backend}")
            args = [scene, "-o", str(folder / OUTPUT[split]), "--backend", backend, "--outline", "1.5", *FLAGS[split]]
            done = run([CYLCAST, "render", *args, "-q"])
            assert done.returncode == 0, done.stderr
            made[split, backend] = files(folder, split)
    return made


@pytest.mark.parametrize("backend", ["cpu", "vulkan"])
@pytest.mark.parametrize("split", ["frames", "rows"])
@pytest.mark.parametrize("ranks", [1, 2, 3, 4])
def test_split_gives_the_bytes_of_one_process(scene, reference, tmp_path, ranks, split, backend):
    args = ["render", scene, "-o", str(tmp_path / OUTPUT[split]), "--split", split, "--backend", backend,
            "--threads", "1", "--outline", "1.5", *FLAGS[split]]
    done = run(mpirun(ranks, args))
    assert done.returncode == 0, done.stderr
    assert files(tmp_path, split) == reference[split, backend]
    assert leftovers(tmp_path) == []
    # rank 0 alone reports the job, as `cylcast render` does
    assert done.stdout.count("\n") == 1, done.stdout
    expected = "5 frames " if split == "frames" else ""
    assert done.stdout.startswith(expected + str(tmp_path / OUTPUT[split]) + ": 40x48 color, 160 cylinders"), done.stdout


def test_frame_range_gives_the_frames_of_the_whole_turntable(scene, reference, tmp_path):
    """A job array's share (--frame-range), by cylcast and by cylcast-mpi."""
    pattern = str(tmp_path / OUTPUT["frames"])
    args = [scene, "-o", pattern, "--backend", "cpu", "--outline", "1.5", *FLAGS["frames"], "--frame-range", "1:3"]
    assert run([CYLCAST, "render", *args, "-q"]).returncode == 0
    done = run(mpirun(2, ["render", *args, "-q", "--threads", "1"]))
    assert done.returncode == 0, done.stderr
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == ["frame_01.png", "frame_02.png", "frame_03.png"]
    for name in written:
        assert (tmp_path / name).read_bytes() == reference["frames", "cpu"][name], name


def test_frame_range_that_is_not_two_numbers_is_refused(scene, tmp_path):
    done = run([CYLCAST, "render", scene, "-o", str(tmp_path / "f_%d.png"), "--frames", "5", "--frame-range", "2-4"])
    assert done.returncode == 2
    assert "--frame-range must be FIRST:LAST" in done.stderr and "'2-4'" in done.stderr
    done = run(mpirun(2, ["render", scene, "-o", str(tmp_path / "f_%d.png"), "--frames", "5", "--frame-range", "2:5"]))
    assert done.returncode == 2
    assert done.stderr.count("--frame-range 2:5 ends past the turntable's last frame, 4") == 1, done.stderr
    assert list(tmp_path.iterdir()) == []
