"""cylcast-mpi --split scene against `cylcast render`'s bytes: each rank holds about
1/P of the cylinders (read as its share of the file, then dealt out by space), and the
image is one process's, bit for bit, for every rank count from 1 to 4 on both
backends, from a scene file and from an HDF5 table. The scene stresses the split:
duplicates that land on other ranks, cylinders that straddle the cuts, shadows and
occlusion that cross ranks, and a scene of fewer cylinders than ranks."""
import json
import math
import pathlib

import pytest

from mpi_run import CYLCAST, leftovers, mpirun, our_lines, run, scene_file

# Every figure feature: point and directional lights with shadows, occlusion, fog,
# highlights, 4 samples, a transparent background; framed (no camera).
FIGURE = {"image": {"width": 36, "height": 28, "spp": 4}, "background": "transparent", "fog": True,
          "ambient_occlusion": {"samples": 3},
          "material": {"specular": 0.4, "shininess": 24},
          "lights": [{"direction": [-1, -1, -0.5], "color": [0.8, 0.8, 0.7]},
                     {"position": [1, 4, 6], "falloff": "inverse_square", "color": [30, 30, 30]}]}


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scenes")
    many = scene_file(folder, cylinders=120, seed=5, **FIGURE)
    table = str(folder / "scene.h5")
    assert run([CYLCAST, "convert", many, "-o", table]).returncode == 0
    defaults = folder / "defaults.json"  # the table holds cylinders alone
    defaults.write_text(json.dumps(FIGURE))
    # Fewer cylinders than ranks: most ranks hold none.
    few = folder / "few.json"
    few.write_text(json.dumps({**FIGURE, "cylinders": [
        {"base": [0, 0, 0], "top": [0, 1.5, 0], "radius": 0.5},
        {"base": [0, 0, 0], "top": [0, 1.5, 0], "radius": 0.5, "color": [0, 1, 0]}]}))
    # Tubes after the cylinders, read whole by each rank and cut into its share: a
    # helix that crosses itself and a bent tube across it, their pieces over every rank.
    helix = [[1.5 * math.cos(0.3 * k), -2 + 0.1 * k, 1.5 * math.sin(0.3 * k)] for k in range(40)]
    tubes = folder / "tubes.json"
    tubes.write_text(json.dumps({**json.loads(pathlib.Path(many).read_text()), "tubes": [
        {"points": helix, "radius": 0.2, "colors": [[0.2, 0.4, 0.9]] * 40},
        {"points": [[-3, 0, 1], [0, 0.5, 1.2], [3, 0, 1]], "radii": [0.3, 0.2, 0.3], "caps": "flat"}]}))
    return {"json": many, "h5": table, "few": str(few), "defaults": str(defaults), "tubes": str(tubes)}


def flags_for(scenes, source):
    return ["--scene-defaults", scenes["defaults"]] if source == "h5" else []


def render_alone(scene, out, backend, extra):
    done = run([CYLCAST, "render", scene, "-o", str(out), "--backend", backend, "-q", *extra])
    assert done.returncode == 0, done.stderr
    return None if "%" in str(out) else out.read_bytes()


@pytest.mark.parametrize("backend", ["cpu", "vulkan"])
@pytest.mark.parametrize("ranks", [1, 2, 3, 4])
@pytest.mark.parametrize("source", ["json", "h5", "few"])
def test_scene_split_gives_the_bytes_of_one_process(scenes, tmp_path, source, ranks, backend):
    extra = ["--outline", "1.5", *flags_for(scenes, source)]
    alone = render_alone(scenes[source], tmp_path / "alone.png", backend, extra)
    out = tmp_path / "split.png"
    done = run(mpirun(ranks, ["render", scenes[source], "-o", str(out), "--split", "scene", "--backend", backend,
                              "--threads", "1", *extra]))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == alone
    assert leftovers(tmp_path) == []
    count = "2 cylinders" if source == "few" else "130 cylinders"
    assert done.stdout.count("\n") == 1 and f": 36x28 color, {count}" in done.stdout, done.stdout


@pytest.mark.parametrize("aov", ["id", "depth", "normal"])
def test_every_aov_of_a_scene_split_is_one_process(scenes, tmp_path, aov):
    extra = ["--aov", aov]
    alone = render_alone(scenes["json"], tmp_path / "alone.png", "cpu", extra)
    out = tmp_path / "split.png"
    done = run(mpirun(3, ["render", scenes["json"], "-o", str(out), "--split", "scene", "--backend", "cpu",
                          "--threads", "1", *extra]))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == alone


@pytest.mark.parametrize("ranks", [1, 3])
@pytest.mark.parametrize("extra", [["--aov", "object"], ["--outline", "1.5"]])
def test_the_objects_of_tubes_in_a_scene_split_are_one_processs(scenes, tmp_path, ranks, extra):
    alone = render_alone(scenes["tubes"], tmp_path / "alone.png", "cpu", extra)
    out = tmp_path / "split.png"
    done = run(mpirun(ranks, ["render", scenes["tubes"], "-o", str(out), "--split", "scene", "--backend", "cpu",
                              "--threads", "1", *extra]))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == alone


@pytest.mark.parametrize("ranks", [2, 3])
@pytest.mark.parametrize("extra", [["--aov", "id"], ["--aov", "object"], ["--every", "3", "--max-streamlines", "77"]])
def test_a_tractogram_read_in_shares_is_one_process(tmp_path, ranks, extra):
    # Each rank reads the .tck twice, holding only the streamlines of its share.
    tck = str(pathlib.Path(__file__).resolve().parents[2] / "scenes" / "bundles.tck")
    extra = ["--width", "48", "--height", "36", "--spp", "1", *extra]
    alone = render_alone(tck, tmp_path / "alone.png", "cpu", extra)
    out = tmp_path / "split.png"
    done = run(mpirun(ranks, ["render", tck, "-o", str(out), "--split", "scene", "--backend", "cpu",
                              "--threads", "1", *extra]))
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == alone


def test_a_turntable_of_a_scene_split_is_one_process(scenes, tmp_path):
    extra = ["--frames", "3", "--orbit", "90", *flags_for(scenes, "h5")]
    alone = tmp_path / "alone"
    alone.mkdir()
    render_alone(scenes["h5"], alone / "f_%d.png", "cpu", extra)
    done = run(mpirun(2, ["render", scenes["h5"], "-o", str(tmp_path / "f_%d.png"), "--split", "scene",
                          "--backend", "cpu", "--threads", "1", *extra]))
    assert done.returncode == 0, done.stderr
    for k in range(3):
        assert (tmp_path / f"f_{k}.png").read_bytes() == (alone / f"f_{k}.png").read_bytes(), k


def test_a_cylinder_broken_in_one_ranks_share_is_told_once(scenes, tmp_path):
    broken = json.loads(pathlib.Path(scenes["json"]).read_text())
    broken["cylinders"][100]["radius"] = -1  # in the last of 3 index shares
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(broken))
    out = tmp_path / "out.png"
    done = run(mpirun(3, ["render", str(path), "-o", str(out), "--split", "scene", "--threads", "1"]))
    assert done.returncode != 0
    lines = our_lines(done.stderr)
    assert len(lines) == 1 and lines[0].startswith("cylcast-mpi: rank 2: ") and "cylinders[100].radius" in lines[0], \
        done.stderr
    assert not out.exists() and leftovers(tmp_path) == []
