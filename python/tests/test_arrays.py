# What Scene accepts and refuses: every dtype and layout of numbers, refused arrays
# and settings named with the CLI's words; the arguments of render and save.
import pydoc

import numpy as np
import pytest

import cylcast
from conftest import SETTINGS

# Values every dtype below holds exactly: the renders must then be the same bits.
BASE = np.array([[0, 0, 0], [-2, 0, 0], [1, -1, 0]])
TOP = np.array([[0, 2, 0], [2, 0, 0], [1, 1, 1]])
RADIUS = np.array([0.5, 0.25, 0.5])


def ids(scene):
    return cylcast.render(scene, aov="id", backend="cpu")


def depth(scene):
    return cylcast.render(scene, aov="depth", backend="cpu")


REFERENCE = depth(cylcast.Scene(BASE.astype(np.float64), TOP.astype(np.float64), RADIUS, **SETTINGS))


@pytest.mark.parametrize("dtype", [np.float16, np.float32, np.float64, np.int32, np.int64, np.uint8, ">f8"])
def test_every_dtype_of_numbers_gives_the_same_render(dtype):
    base = BASE.astype(dtype) if np.dtype(dtype).kind == "f" else BASE + 2  # unsigned: no negatives
    top = TOP.astype(dtype) if np.dtype(dtype).kind == "f" else TOP + 2
    offset = 0 if np.dtype(dtype).kind == "f" else 2
    reference = depth(cylcast.Scene(BASE + offset, TOP + offset, RADIUS, **SETTINGS))
    assert np.array_equal(depth(cylcast.Scene(base, top, RADIUS.astype(np.float32), **SETTINGS)), reference)
    if np.dtype(dtype).kind == "f":
        assert np.array_equal(reference, REFERENCE)


@pytest.mark.parametrize("layout", ["fortran", "transposed", "strided", "lists", "broadcast"])
def test_every_layout_gives_the_same_render(layout):
    if layout == "fortran":
        base, top = np.asfortranarray(BASE, dtype=np.float32), np.asfortranarray(TOP, dtype=np.float64)
    elif layout == "transposed":
        base, top = np.ascontiguousarray(BASE.T, dtype=np.float64).T, np.ascontiguousarray(TOP.T).T
    elif layout == "strided":
        base = np.zeros((6, 6), dtype=np.float32)
        base[::2, ::2] = BASE
        base, top = base[::2, ::2], np.repeat(TOP, 2, axis=0)[::2]
    elif layout == "lists":
        base, top = BASE.tolist(), TOP.tolist()
    else:
        base, top = BASE, TOP
    radius = 0.5 if layout == "broadcast" else RADIUS
    reference = REFERENCE if layout != "broadcast" else depth(cylcast.Scene(BASE, TOP, np.full(3, 0.5), **SETTINGS))
    assert np.array_equal(depth(cylcast.Scene(base, top, radius, **SETTINGS)), reference)


def test_color_and_caps_broadcast_from_one_value():
    one = cylcast.Scene(BASE, TOP, RADIUS, color=[0.2, 0.5, 0.7], caps=False, **SETTINGS)
    each = cylcast.Scene(BASE, TOP, RADIUS, color=np.tile([0.2, 0.5, 0.7], (3, 1)), caps=np.zeros(3, bool), **SETTINGS)
    assert np.array_equal(cylcast.render(one, backend="cpu"), cylcast.render(each, backend="cpu"))
    assert not np.array_equal(cylcast.render(one, backend="cpu"),
                              cylcast.render(cylcast.Scene(BASE, TOP, RADIUS, **SETTINGS), backend="cpu"))


def refused(message, *arrays, **settings):
    with pytest.raises(ValueError) as error:
        cylcast.Scene(*arrays, **settings)
    assert str(error.value) == message


def test_bad_arrays_are_named_with_row_and_value():
    nan_base = BASE.astype(np.float64)
    nan_base[1, 0] = np.nan
    refused("cylcast.Scene: base[1][0] must be a finite number, got nan", nan_base, TOP, RADIUS)
    refused("cylcast.Scene: top[2][1] must be a finite number, got inf",
            BASE, np.where(np.arange(9).reshape(3, 3) == 7, np.inf, TOP), RADIUS)
    refused("cylcast.Scene: radius[1] must be > 0, got -1", BASE, TOP, [0.5, -1, 0.5])
    refused("cylcast.Scene: radius[0] must be > 0, got 0", BASE, TOP, 0)
    refused("cylcast.Scene: top[1] must differ from base[1], got [-2, 0, 0]", BASE, np.array([TOP[0], BASE[1], TOP[2]]), RADIUS)
    refused("cylcast.Scene: base[0][2] must be between -1e9 and 1e9, got 2e+09",
            np.array([[0, 0, 2e9], BASE[1], BASE[2]]), TOP, RADIUS)
    refused("cylcast.Scene: color[0][0] must be >= 0, got -0.5", BASE, TOP, RADIUS, np.tile([-0.5, 0, 0], (3, 1)))


def test_wrong_shapes_and_dtypes_are_refused():
    refused("cylcast.Scene: base must be an N x 3 array, got shape (3, 2)", BASE[:, :2], TOP, RADIUS)
    refused("cylcast.Scene: base must be an N x 3 array, got shape (3,)", [1, 2, 3], TOP, RADIUS)
    refused("cylcast.Scene: top must have a row for each of the 3 cylinders, got 2", BASE, TOP[:2], RADIUS)
    refused("cylcast.Scene: radius must have a row for each of the 3 cylinders, got 2", BASE, TOP, RADIUS[:2])
    refused("cylcast.Scene: radius must be a scalar or an array of N values, got shape (3, 1)", BASE, TOP, RADIUS[:, None])
    refused("cylcast.Scene: color must be an N x 3 array, got shape (3, 4)", BASE, TOP, RADIUS, np.zeros((3, 4)))
    refused("cylcast.Scene: base must be an array of numbers, got dtype bool", BASE > 0, TOP, RADIUS)
    refused("cylcast.Scene: base must be an array of numbers, got dtype complex128", BASE + 0j, TOP, RADIUS)
    refused("cylcast.Scene: radius must be an array of numbers, got dtype <U3", BASE, TOP, "0.5")
    refused("cylcast.Scene: caps must be booleans (True: capped, False: an open tube), got dtype int64",
            BASE, TOP, RADIUS, None, np.ones(3, dtype=np.int64))
    with pytest.raises(ValueError, match="base must be an array of numbers"):
        cylcast.Scene([[0, 0, 0], [1, 1]], TOP, RADIUS)


def test_settings_are_checked_by_the_scene_file_rules():
    refused("cylcast.Scene: camera.fov must be > 0 and < 180, got 200", BASE, TOP, RADIUS,
            camera=dict(eye=[0, 0, 5], target=[0, 0, 0], fov=200))
    refused("cylcast.Scene: camera.eye[0] must be a finite number, got nan", BASE, TOP, RADIUS,
            camera=dict(eye=[np.nan, 0, 5], target=[0, 0, 0]))
    refused("cylcast.Scene: image.width must be in 1..16384, got 0", BASE, TOP, RADIUS, width=0)
    refused("cylcast.Scene: lights[0].direction must not be the zero vector, got [0,0,0]", BASE, TOP, RADIUS,
            lights=[dict(direction=np.zeros(3, dtype=np.int64))])
    with pytest.raises(ValueError, match="cylcast.Scene: colour is not a known key"):
        cylcast.Scene(BASE, TOP, RADIUS, colour=[1, 0, 0])
    with pytest.raises(ValueError, match="cylinders are given as the arrays"):
        cylcast.Scene(BASE, TOP, RADIUS, cylinders=[])
    scene = cylcast.Scene(BASE, TOP, RADIUS, image=dict(width=20), height=10, shadows=False, ambient=np.float32(0.25))
    assert (len(scene), scene.width, scene.height) == (3, 20, 10)
    assert not scene.warnings
    assert "0-255 values? divide them by 255" in cylcast.Scene(BASE, TOP, RADIUS, color=[200, 100, 50]).warnings[0]


def test_render_and_save_refuse_bad_arguments(tmp_path):
    scene = cylcast.Scene(BASE, TOP, RADIUS, **SETTINGS)
    for kwargs, message in [(dict(aov="colour"), 'aov must be "color", "id", "depth", "normal" or "object", got "colour"'),
                            (dict(backend="gpu"), 'backend must be "auto", "vulkan" or "cpu", got "gpu"'),
                            (dict(threads=0), "threads must be an integer from 1 to 1024, got 0")]:
        with pytest.raises(ValueError, match=message):
            cylcast.render(scene, **kwargs)
    with pytest.raises(ValueError, match="the id AOV is written as an 8-bit PNG"):
        cylcast.save(ids(scene), tmp_path / "id.pfm")
    with pytest.raises(ValueError, match=r"a normal image must be H x W x 3, got shape \(48, 64\)"):
        cylcast.save(depth(scene), tmp_path / "n.pfm", aov="normal")
    with pytest.raises(ValueError, match="d.jpg: unknown image format ..jpg.; the known ones are .png"):
        cylcast.save(depth(scene), tmp_path / "d.jpg")
    assert not list(tmp_path.iterdir())


def test_help_shows_the_docstrings():
    text = pydoc.render_doc(cylcast.render)
    assert "KeyboardInterrupt" in text and '"id":     uint32 H x W' in text
    assert "base, top: N x 3 arrays" in pydoc.render_doc(cylcast.Scene)


# Two tubes as a ragged array and as the scene file's "tubes".
POINTS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 1, 0], [-1, -1, 1]], dtype=np.float64)
OFFSETS = np.array([0, 3, 5])
TUBES_FILE = {"tubes": [{"points": POINTS[:3].tolist(), "radii": [0.3, 0.2, 0.25], "caps": ["flat", "round"]},
                        {"points": POINTS[3:].tolist(), "radii": [0.1, 0.15], "caps": ["flat", "round"]}]}


def file_settings():
    """SETTINGS as a scene file states them."""
    settings = dict(SETTINGS)
    settings["image"] = {key: settings.pop(key) for key in ("width", "height", "spp")}
    return settings


def test_tubes_from_a_ragged_array_are_the_scene_files_tubes(tmp_path):
    import json
    path = tmp_path / "tubes.json"
    path.write_text(json.dumps({**TUBES_FILE, "cylinders": [], **file_settings()}))
    tubes = cylcast.Tubes(POINTS, OFFSETS, [0.3, 0.2, 0.25, 0.1, 0.15], caps=("flat", "round"))
    assert len(tubes) == 2
    scene = cylcast.Scene(tubes=tubes, **SETTINGS)
    assert len(scene) == 3
    assert np.array_equal(depth(scene), depth(cylcast.load(path)))
    # After cylinders, with int32 offsets and float32 points, one radius and a colour a tube.
    both = cylcast.Scene(BASE, TOP, RADIUS, tubes=cylcast.Tubes(POINTS.astype(np.float32), OFFSETS.astype(np.int32),
                                                               0.2, color=[[1, 0, 0], [0, 0, 1]]), **SETTINGS)
    assert len(both) == 6
    assert ids(both).max() == 6


def test_bad_tubes_are_named_with_row_and_value():
    with pytest.raises(ValueError, match=r"^cylcast.Scene: tubes.radius\[4\] must be > 0, got 0$"):
        cylcast.Scene(tubes=cylcast.Tubes(POINTS, OFFSETS, [1, 1, 1, 1, 0]))
    with pytest.raises(ValueError, match=r"^cylcast.Scene: tubes.offsets\[2\] must be 5, the number of points, got 4$"):
        cylcast.Scene(tubes=cylcast.Tubes(POINTS, [0, 3, 4], 1))
    with pytest.raises(ValueError, match=r"^cylcast.Scene: tubes.offsets\[1\] must be > tubes.offsets\[0\] \(0\)"):
        cylcast.Scene(tubes=cylcast.Tubes(POINTS, [0, 0, 5], 1))
    with pytest.raises(ValueError, match=r"tubes.points must be an N x 3 array, got shape \(5, 2\)"):
        cylcast.Tubes(POINTS[:, :2], OFFSETS, 1)
    with pytest.raises(ValueError, match=r'tubes.caps\[1\] must be "flat", "round" or "none", got'):
        cylcast.Tubes(POINTS, OFFSETS, 1, caps=("flat", "square"))
    with pytest.raises(ValueError, match=r"^cylcast.Scene: tubes must be a cylcast.Tubes, got dict$"):
        cylcast.Scene(tubes={"points": POINTS})


def test_cones_and_ends_are_the_scene_files_radii_and_caps(tmp_path):
    import json
    path = tmp_path / "cones.json"
    cylinders = [{"base": b, "top": t, "radii": [r, 0.1], "caps": ["round", "none"]}
                 for b, t, r in zip(BASE.tolist(), TOP.tolist(), RADIUS.tolist())]
    path.write_text(json.dumps({"cylinders": cylinders, **file_settings()}))
    scene = cylcast.Scene(BASE, TOP, RADIUS, top_radius=0.1, ends=("round", "none"), **SETTINGS)
    assert np.array_equal(depth(scene), depth(cylcast.load(path)))
    numbers = cylcast.Scene(BASE, TOP, RADIUS, top_radius=np.full(3, 0.1), ends=np.tile([1, 2], (3, 1)), **SETTINGS)
    assert np.array_equal(depth(numbers), depth(scene))
    with pytest.raises(ValueError, match=r"^cylcast.Scene: ends\[1\]\[0\] must be 0 \(flat\), 1 \(round\) or 2 \(none\), got 7$"):
        cylcast.Scene(BASE, TOP, RADIUS, ends=[[0, 0], [7, 0], [0, 0]])


def test_the_object_aov_gives_a_tube_one_value(tmp_path):
    scene = cylcast.Scene(BASE, TOP, RADIUS, tubes=cylcast.Tubes(POINTS, OFFSETS, 0.2), **SETTINGS)
    objects = cylcast.render(scene, aov="object", backend="cpu")
    assert objects.dtype == np.uint32 and objects.shape == (48, 64)
    first_pieces = np.array([0, 1, 2, 3, 4, 4, 6], dtype=np.uint32)  # by id: the tubes' pieces are 4 to 6
    assert np.array_equal(objects, first_pieces[ids(scene)])
    cylcast.save(objects, tmp_path / "objects.png", aov="object")
    assert (tmp_path / "objects.png").stat().st_size > 0
