"""A rank that fails ends the whole job with one line from cylcast-mpi (the failing
rank's), a non-zero exit, no partial or temporary file, and no hang: bad input seen
by one rank, a rank killed by a signal, mpirun interrupted, and an output folder
that disappears mid-run."""
import os
import pathlib
import shutil
import signal
import subprocess
import time
import uuid

import pytest

from mpi_run import TIMEOUT, leftovers, mpirun, our_lines, run, scene_file, whole_png


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return scene_file(tmp_path_factory.mktemp("scene"), cylinders=400)


# Long enough to be caught mid-run, however loaded the machine: 400 frames of about
# 0.15 s a rank, stopped after the first.
FRAMES = 400


def long_turntable(scene, folder):
    return ["render", scene, "-o", str(folder / "f_%03d.png"), "--frames", str(FRAMES), "--width", "160", "--height", "160",
            "--spp", "4", "--backend", "cpu", "--threads", "1", "-q"]


class Job:
    """mpirun started in the background, its ranks findable by a mark in their environment."""

    def __init__(self, command):
        self.mark = uuid.uuid4().hex
        env = dict(os.environ, CYLCAST_TEST_JOB=self.mark)
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)

    def rank_pid(self, rank):
        wanted = {f"CYLCAST_TEST_JOB={self.mark}", f"OMPI_COMM_WORLD_RANK={rank}"}
        for entry in pathlib.Path("/proc").iterdir():
            try:
                if entry.name.isdigit() and wanted <= set((entry / "environ").read_bytes().decode(errors="replace").split("\0")):
                    return int(entry.name)
            except OSError:
                continue  # gone, or not ours to read
        raise AssertionError(f"no process of rank {rank}")

    def cpu_seconds(self, rank):
        """The CPU time rank `rank` has used so far; 0 before it starts."""
        try:
            stat = (pathlib.Path("/proc") / str(self.rank_pid(rank)) / "stat").read_text()
        except (AssertionError, OSError):
            return 0
        fields = stat.rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime

    def finish(self):
        out, err = self.process.communicate(timeout=TIMEOUT)  # no hang
        return self.process.returncode, out, err


def wait_for(condition, seconds=60):
    end = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.02)


def frames_in(folder):
    return sorted(p for p in folder.iterdir() if p.name.startswith("f_"))


@pytest.mark.parametrize("split", ["frames", "rows"])
def test_bad_input_on_one_rank_is_told_once_by_that_rank(scene, tmp_path, split):
    broken = tmp_path / "broken.json"
    broken.write_text('{"cylinders": [')
    args = lambda s: ["render", s, "-o", str(tmp_path / "f_%02d.png"), "--frames", "3", "--split", split]
    done = run(mpirun(2, [args(scene), args(str(broken))]))
    assert done.returncode == 2
    lines = our_lines(done.stderr)
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"cylcast-mpi: rank 1: {broken}: invalid JSON"), lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.json"]


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_a_rank_killed_by_a_signal_ends_the_job_leaving_whole_frames(scene, tmp_path, how):
    job = Job(mpirun(2, long_turntable(scene, tmp_path)))
    wait_for(lambda: frames_in(tmp_path))
    os.kill(job.rank_pid(1), how)
    code, _, err = job.finish()
    assert code != 0
    assert our_lines(err) == [], err  # the killed rank says nothing, the others are stopped: mpirun tells
    written = frames_in(tmp_path)
    assert 0 < len(written) < FRAMES
    assert all(whole_png(p) for p in written)
    assert leftovers(tmp_path) == []


def test_interrupting_mpirun_stops_every_rank_leaving_whole_frames(scene, tmp_path):
    job = Job(mpirun(2, long_turntable(scene, tmp_path)))
    wait_for(lambda: frames_in(tmp_path))
    job.process.send_signal(signal.SIGTERM)
    code, _, err = job.finish()
    assert code != 0
    assert len(our_lines(err)) <= 1, err
    written = frames_in(tmp_path)
    assert 0 < len(written) < FRAMES
    assert all(whole_png(p) for p in written)
    assert leftovers(tmp_path) == []


def remove_while_written(folder):
    """rmtree, again while a rank makes a file in the folder between its listing and
    its rmdir (which then fails: the folder is not empty)."""
    for _ in range(100):
        try:
            shutil.rmtree(folder)
            return
        except FileNotFoundError:
            return
        except OSError:
            time.sleep(0.01)
    raise AssertionError(f"{folder} could not be removed")


@pytest.mark.parametrize("split", ["frames", "rows"])
def test_an_output_folder_that_disappears_ends_the_job_with_one_line(scene, tmp_path, split):
    out = tmp_path / "out"
    out.mkdir()
    if split == "frames":
        args = long_turntable(scene, out)
    else:  # one image of several seconds a rank, which rank 0 writes at its end
        args = ["render", scene, "-o", str(out / "image.png"), "--width", "3000", "--height", "3000", "--spp", "4",
                "--backend", "cpu", "--threads", "1", "--split", "rows", "-q"]
    job = Job(mpirun(2, args))
    if split == "frames":
        wait_for(lambda: frames_in(out))
    else:  # once rank 1 renders
        wait_for(lambda: job.cpu_seconds(1) > 0.5)
    remove_while_written(out)
    code, _, err = job.finish()
    assert code != 0
    lines = our_lines(err)
    assert len(lines) == 1, err
    assert "cannot create the output file" in lines[0] or "No such file or directory" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # nothing left, not even the folder
