# The tractogram readers against nibabel, which dipy and most tractography tools read
# them with: files nibabel writes, in every orientation its TrackVis writer handles,
# give cylcast's tubes through the very points nibabel reads back (world mm, RAS+).
import json

import nibabel as nib  # python3-nibabel, which scripts/setup-debian.sh installs for the tests
import numpy as np
import pytest
from nibabel.streamlines import Field, TckFile, Tractogram, TrkFile


def random_lines():
    rng = np.random.default_rng(7)
    lines = [(rng.normal(size=(n, 3)).cumsum(axis=0) * 4 + [10, -20, 5]).astype(np.float32) for n in (6, 1, 15, 2)]
    lines[3][1] = lines[3][0] + [0, 0, 3]  # a straight one, along z
    return lines


def pieces(path, cli, tmp_path):
    """The bases and tops of the tubes cylcast draws for `path`, in order."""
    out = tmp_path / "scene.json"
    cli("convert", path, "-o", out)
    cylinders = json.loads(out.read_text())["cylinders"]
    return np.array([c["base"] for c in cylinders]), np.array([c["top"] for c in cylinders]), cylinders


def expected(lines):
    bases, tops = [], []
    for line in lines:
        if len(line) == 1:
            bases.append(line[0])
            tops.append(line[0])
        bases.extend(line[:-1])
        tops.extend(line[1:])
    return np.array(bases), np.array(tops)


def trk_header(affine, order, sizes=(1.5, 2.0, 1.25), dims=(100, 120, 90)):
    return {Field.VOXEL_TO_RASMM: np.array(affine, float), Field.VOXEL_SIZES: np.array(sizes),
            Field.DIMENSIONS: np.array(dims), Field.VOXEL_ORDER: order}


AFFINES = {
    "las-affine": [[-1.5, 0, 0, 90], [0, 2, 0, -120], [0, 0, 1.25, -60], [0, 0, 0, 1]],
    "ras-affine": [[1.5, 0, 0, -70], [0, 2, 0, -120], [0, 0, 1.25, -60], [0, 0, 0, 1]],
    "oblique": [[1.4, 0.3, 0, -70], [-0.2, 1.9, 0.1, -120], [0, -0.1, 1.2, -60], [0, 0, 0, 1]],
}


@pytest.mark.parametrize("affine", sorted(AFFINES))
@pytest.mark.parametrize("order", [b"RAS", b"LPS", b"LAS"])
def test_trk_points_are_nibabels(affine, order, cli, tmp_path):
    lines = random_lines()
    path = tmp_path / "t.trk"
    TrkFile(Tractogram(lines, affine_to_rasmm=np.eye(4)), header=trk_header(AFFINES[affine], order)).save(str(path))
    truth = nib.streamlines.load(str(path)).streamlines  # what nibabel reads back, in RAS+ mm
    bases, tops, _ = pieces(path, cli, tmp_path)
    want_bases, want_tops = expected([np.asarray(s) for s in truth])
    np.testing.assert_allclose(bases, want_bases, atol=1e-4)
    np.testing.assert_allclose(tops, want_tops, atol=1e-4)


def test_tck_points_colours_and_objects(cli, tmp_path):
    lines = random_lines()
    path = tmp_path / "t.tck"
    TckFile(Tractogram(lines, affine_to_rasmm=np.eye(4))).save(str(path))
    bases, tops, cylinders = pieces(path, cli, tmp_path)
    want_bases, want_tops = expected(lines)
    np.testing.assert_array_equal(bases.astype(np.float32), want_bases)
    np.testing.assert_array_equal(tops.astype(np.float32), want_tops)
    # The straight streamline runs along z: pure blue; each streamline is one object.
    along_z = cylinders[len(want_bases) - 1]
    assert along_z["color"] == [0, 0, 1]
    objects = [c["object"] for c in cylinders]
    assert objects == [0] * 5 + [1] + [2] * 14 + [3]


def test_tck_options_thin_and_sample(cli, tmp_path):
    lines = [np.stack([np.arange(10.0), np.zeros(10), np.full(10, float(s))], axis=1).astype(np.float32)
             for s in range(8)]
    path = tmp_path / "t.tck"
    TckFile(Tractogram(lines, affine_to_rasmm=np.eye(4))).save(str(path))
    out = tmp_path / "scene.json"
    cli("convert", path, "-o", out, "--every", 4, "--max-streamlines", 3, "--streamline-radius", 0.25,
        "--color", "0.5,0.25,0")
    cylinders = json.loads(out.read_text())["cylinders"]
    assert [c["base"][2] for c in cylinders[::3]] == [0, 2, 5]  # streamlines 0, 8/3 and 16/3, rounded down
    assert [c["top"][0] for c in cylinders[:3]] == [4, 8, 9]    # points 0, 4, 8 and the last
    assert {c["radius"] for c in cylinders} == {0.25}
    assert all(c["color"] == [0.5, 0.25, 0] for c in cylinders)


def test_load_takes_the_tractogram_options(tmp_path):
    import cylcast

    lines = [np.stack([np.arange(10.0), np.zeros(10), np.full(10, float(s))], axis=1).astype(np.float32)
             for s in range(8)]
    path = tmp_path / "t.tck"
    TckFile(Tractogram(lines, affine_to_rasmm=np.eye(4))).save(str(path))
    assert len(cylcast.load(path)) == 8 * 9
    assert len(cylcast.load(path, every=4, max_streamlines=3, streamline_radius=0.5, color=(1, 0, 0))) == 3 * 3
    with pytest.raises(ValueError, match="every must be a whole number >= 1, got 0"):
        cylcast.load(path, every=0)
    with pytest.raises(ValueError, match=r"streamlines.color\[1\] must be in \[0, 1\], got 2"):
        cylcast.load(path, color=(0, 2, 0))


def test_tubes_from_nibabel_streamlines_read_them_in_place(tmp_path):
    import cylcast

    lines = random_lines()
    path = tmp_path / "t.tck"
    TckFile(Tractogram(lines, affine_to_rasmm=np.eye(4))).save(str(path))
    streamlines = nib.streamlines.load(str(path)).streamlines
    tubes = cylcast.Tubes.from_streamlines(streamlines)
    assert np.shares_memory(tubes.points, streamlines._data)
    assert list(tubes.offsets) == [0, 6, 7, 22, 24]
    from_list = cylcast.Tubes.from_streamlines([np.asarray(s) for s in streamlines])
    np.testing.assert_array_equal(from_list.points, tubes.points)
    np.testing.assert_array_equal(from_list.color, tubes.color)
    assert tubes.color[22].tolist() == [0, 0, 1]  # the straight streamline, along z
    # As many pieces as the importer draws of the same file, at the importer's radius.
    scene = cylcast.Scene(tubes=tubes)
    assert len(scene) == len(cylcast.load(path))
    extent = np.ptp(np.concatenate(lines), axis=0)
    assert tubes.radius[0] == pytest.approx(1e-3 * np.linalg.norm(extent))
