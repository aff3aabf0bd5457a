# A scene from numpy renders to the very bits the CLI writes for the same scene as a
# scene file, on both backends; check() is `cylcast check`.
import json
import pathlib

import numpy as np
import pytest

import cylcast
from conftest import SETTINGS, helix, read_pfm


def scene_file(path, base, top, radius, color, **settings):
    """The scene as a scene file, the floats written to read back as they are."""
    cylinders = [dict(base=b, top=t, radius=r, color=c)
                 for b, t, r, c in zip(base.tolist(), top.tolist(), radius.tolist(), color.tolist())]
    settings = dict(settings)
    settings["image"] = dict(width=settings.pop("width"), height=settings.pop("height"), spp=settings.pop("spp"))
    path.write_text(json.dumps(dict(settings, cylinders=cylinders)))
    return path


def same_bits(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a.view(np.uint32), b.view(np.uint32))


@pytest.mark.parametrize("backend", ["cpu", "vulkan"])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_numpy_scene_renders_as_the_cli_renders_its_scene_file(tmp_path, cli, backend, dtype):
    arrays = helix(dtype=dtype)
    scene = cylcast.Scene(*arrays, **SETTINGS)
    path = scene_file(tmp_path / "helix.json", *arrays, **SETTINGS)
    for aov in ("color", "depth", "normal"):
        cli("render", path, "-o", tmp_path / f"{aov}.pfm", "--aov", aov, "--backend", backend, "--quiet")
        image = cylcast.render(scene, aov=aov, backend=backend)
        assert image.dtype == np.float32 and image.shape[:2] == (48, 64)
        assert same_bits(image, read_pfm(tmp_path / f"{aov}.pfm")), aov
    ids = cylcast.render(scene, aov="id", backend=backend)
    assert ids.dtype == np.uint32 and ids.shape == (48, 64)
    assert set(np.unique(ids)) > {0, 1}
    cli("render", path, "-o", tmp_path / "id.png", "--aov", "id", "--backend", backend, "--quiet")
    cylcast.save(ids, tmp_path / "saved_id.png")
    assert (tmp_path / "saved_id.png").read_bytes() == (tmp_path / "id.png").read_bytes()


def test_save_writes_the_bytes_of_the_cli(tmp_path, cli):
    scene = cylcast.Scene(*helix(), **SETTINGS)
    path = scene_file(tmp_path / "helix.json", *helix(), **SETTINGS)
    for aov, name in [("color", "c.png"), ("depth", "d.png"), ("normal", "n.png"), ("color", "c.pfm")]:
        cli("render", path, "-o", tmp_path / name, "--aov", aov, "--backend", "cpu", "--quiet")
        cylcast.save(cylcast.render(scene, aov=aov, backend="cpu"), tmp_path / f"saved_{name}", aov=aov)
        assert (tmp_path / f"saved_{name}").read_bytes() == (tmp_path / name).read_bytes(), name


def test_a_framed_scene_matches_the_cli(tmp_path, cli):
    settings = dict(width=40, height=30)
    path = scene_file(tmp_path / "framed.json", *helix(), spp=1, **settings)
    cli("render", path, "-o", tmp_path / "framed.pfm", "--backend", "cpu", "--quiet")
    image = cylcast.render(cylcast.Scene(*helix(), **settings), backend="cpu")
    assert same_bits(image, read_pfm(tmp_path / "framed.pfm"))


def test_load_reads_what_render_reads(tmp_path, cli):
    table = tmp_path / "pipes.csv"
    table.write_text("x0,y0,z0,x1,y1,z1,radius\n0,0,0,0,2,0,0.5\n-2,0,0,2,0,0,0.25\n")
    scene = cylcast.load(table)
    assert len(scene) == 2 and (scene.width, scene.height) == (1280, 960)
    cli("render", table, "-o", tmp_path / "pipes.pfm", "--aov", "depth", "--backend", "cpu", "--quiet")
    assert same_bits(cylcast.render(scene, aov="depth", backend="cpu"), read_pfm(tmp_path / "pipes.pfm"))


@pytest.mark.parametrize("style", ["licorice", "sticks", "ball-and-stick"])
def test_load_draws_a_molecule_in_the_style_asked(tmp_path, cli, style):
    molecule = pathlib.Path(__file__).resolve().parents[2] / "scenes" / "ethanol.pdb"
    scene = cylcast.load(molecule, style=style)
    cli("render", molecule, "-o", tmp_path / "m.pfm", "--aov", "depth", "--style", style, "--backend", "cpu",
        "--quiet")
    assert same_bits(cylcast.render(scene, aov="depth", backend="cpu"), read_pfm(tmp_path / "m.pfm"))
    with pytest.raises(ValueError, match='style must be "licorice", "sticks" or "ball-and-stick", got "cpk"'):
        cylcast.load(molecule, style="cpk")


def test_load_without_a_style_draws_as_the_cli_without_one(tmp_path, cli):
    # A crystal is ball-and-stick, a molecule licorice: a ball at each of the crystal's 16 atoms drawn.
    root = pathlib.Path(__file__).resolve().parents[2]
    crystal, molecule = root / "tests" / "data" / "monoclinic.cif", root / "scenes" / "ethanol.pdb"
    assert len(cylcast.load(crystal)) == len(cylcast.load(crystal, style="sticks")) + 16
    assert len(cylcast.load(crystal)) == len(cylcast.load(crystal, style="ball-and-stick"))
    assert len(cylcast.load(molecule)) == len(cylcast.load(molecule, style="licorice"))
    cli("render", crystal, "-o", tmp_path / "c.pfm", "--aov", "depth", "--backend", "cpu", "--quiet")
    assert same_bits(cylcast.render(cylcast.load(crystal), aov="depth", backend="cpu"), read_pfm(tmp_path / "c.pfm"))


def test_load_refuses_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": -1}]}')
    with pytest.raises(ValueError, match=r"bad.json: cylinders\[0\].radius must be > 0, got -1"):
        cylcast.load(bad)
    (tmp_path / "scene.txt").write_text("0 0 0 0 1 0 0.5\n")
    with pytest.raises(ValueError, match=r"scene.txt: unknown kind of file '.txt'"):
        cylcast.load(tmp_path / "scene.txt")


def test_an_h5py_table_loads_as_the_same_table_as_csv(tmp_path, cli):
    h5py = pytest.importorskip("h5py")
    base, top, radius, color = helix(dtype=np.float32)
    caps = np.arange(len(radius)) % 3 != 0
    table = tmp_path / "helix.h5"
    with h5py.File(table, "w") as f:
        f["base"], f["top"], f["radius"], f["color"], f["caps"] = base, top, radius, color, caps
    rows = ["x0,y0,z0,x1,y1,z1,radius,r,g,b,caps"]
    for b, t, r, c, k in zip(base.tolist(), top.tolist(), radius.tolist(), color.tolist(), caps.tolist()):
        rows.append(",".join(repr(v) for v in [*b, *t, r, *c]) + f",{int(k)}")
    csv = tmp_path / "helix.csv"
    csv.write_text("\n".join(rows) + "\n")
    scene = cylcast.load(table)
    assert len(scene) == len(radius)
    depth = cylcast.render(scene, aov="depth", backend="cpu")
    assert same_bits(depth, cylcast.render(cylcast.load(csv), aov="depth", backend="cpu"))
    cli("render", table, "-o", tmp_path / "helix.pfm", "--aov", "depth", "--backend", "cpu", "--quiet")
    assert same_bits(depth, read_pfm(tmp_path / "helix.pfm"))


def test_an_h5py_table_with_a_bad_radius_is_refused_naming_the_row(tmp_path):
    h5py = pytest.importorskip("h5py")
    table = tmp_path / "bad.h5"
    with h5py.File(table, "w") as f:
        f["base"] = np.zeros((2, 3))
        f["top"] = np.ones((2, 3))
        f["radius"] = np.array([1.0, -1.0])
    with pytest.raises(ValueError, match=r"bad.h5: radius\[1\] must be > 0, got -1"):
        cylcast.load(table)


def test_check_compares_every_aov():
    result = cylcast.check(cylcast.Scene(*helix(), **SETTINGS))
    assert result["pass"] and result["tolerance"] == "exact"
    assert set(result["aovs"]) == {"color", "id", "depth", "normal"}
    for aov in result["aovs"].values():
        assert aov["pass"] and aov["compared"] == aov["identical"] == 64 * 48 and aov["different"] == 0
    assert "llvmpipe" in result["vulkan"] and result["cpu"].startswith("cpu")


def test_figure_keys_and_a_transparent_background_match_the_cli(tmp_path, cli):
    arrays = helix()
    figure = dict(SETTINGS, background="transparent", ambient_occlusion=dict(samples=4, distance=1.0),
                  material=dict(specular=0.4, shininess=20), fog=True)
    scene = cylcast.Scene(*arrays, **figure)
    image = cylcast.render(scene, backend="cpu")
    assert image.shape == (48, 64, 4)
    alpha = image[:, :, 3]
    assert alpha.min() == 0.0 and alpha.max() == 1.0
    assert np.all(image[alpha == 0][:, :3] == 0), "no background colour behind alpha 0"
    assert same_bits(image, cylcast.render(scene, backend="vulkan"))
    path = scene_file(tmp_path / "figure.json", *arrays, **figure)
    cli("render", path, "-o", tmp_path / "cli.png", "--backend", "cpu", "--quiet")
    cylcast.save(image, tmp_path / "numpy.png")
    assert (tmp_path / "numpy.png").read_bytes() == (tmp_path / "cli.png").read_bytes()
    with pytest.raises(ValueError, match="PFM has none"):
        cylcast.save(image, tmp_path / "numpy.pfm")
