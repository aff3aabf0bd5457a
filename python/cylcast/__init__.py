"""cylcast: ray-cast scenes of capped cylinders from numpy arrays.

The renderer of the cylcast command line, as a module: the same scenes, the same
checks and messages, the same images bit for bit, on the CPU or with Vulkan.

    import numpy as np
    import cylcast

    t = np.linspace(0, 4 * np.pi, 60)
    points = np.stack([np.cos(t), t / 4, np.sin(t)], axis=1)
    scene = cylcast.Scene(points[:-1], points[1:], 0.1, lights=[dict(direction=[-1, -2, -1])])
    image = cylcast.render(scene)        # H x W x 3 float32, linear RGB
    cylcast.save(image, "helix.png")     # sRGB, as `cylcast render -o helix.png` writes it

Bad input raises ValueError with the command line's message, a failed render
RuntimeError; Ctrl-C stops a render and raises KeyboardInterrupt.
"""

import json
import math
import os

import numpy as np

from . import _cylcast

__all__ = ["Scene", "load", "render", "save", "check", "__version__"]
__version__ = _cylcast.version()

_SOURCE = "cylcast.Scene"
_READ_IN_PLACE = (np.dtype(np.float32), np.dtype(np.float64))


def _fail(problem):
    raise ValueError(f"{_SOURCE}: {problem}")


def _numbers(value, name):
    """value as a float32 or float64 array: read in place when it is one, else
    converted (float16 and integers exactly)."""
    try:
        array = np.asarray(value)
    except ValueError as e:
        _fail(f"{name} must be an array of numbers: {e}")
    if array.dtype.kind not in "fiu":
        _fail(f"{name} must be an array of numbers, got dtype {array.dtype}")
    return array if array.dtype in _READ_IN_PLACE else array.astype(np.float64)


def _rows_of(value, name, columns, rows=None):
    """An N x columns array; with `rows`, one row of `columns` stands for every row."""
    array = _numbers(value, name)
    if rows is not None and array.shape == (columns,):
        return np.broadcast_to(array, (rows, columns))  # stride 0: nothing copied
    if array.ndim != 2 or array.shape[1] != columns:
        _fail(f"{name} must be an N x {columns} array, got shape {array.shape}")
    return array


def _column(value, name, rows, numbers=True):
    """N values, or one value (a scalar) for every row."""
    array = _numbers(value, name) if numbers else np.asarray(value)
    if array.ndim == 0:
        return np.broadcast_to(array, (rows,))
    if array.ndim != 1:
        _fail(f"{name} must be a scalar or an array of N values, got shape {array.shape}")
    return array


def _caps(value, rows):
    if value is None:
        return None
    array = _column(value, "caps", rows, numbers=False)
    if array.dtype != np.bool_:
        _fail(f"caps must be booleans (True: capped, False: an open tube), got dtype {array.dtype}")
    return array


def _plain(value):
    """What json cannot write by itself: numpy's arrays and scalars."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise ValueError(f"{_SOURCE}: the settings hold numbers, strings, booleans, lists and dicts, "
                     f"got {type(value).__name__}: {value!r}")


def _refuse_non_finite(value, path):
    """JSON has no NaN or infinity: name the setting that holds one."""
    if isinstance(value, dict):
        for key, item in value.items():
            _refuse_non_finite(item, f"{path}.{key}" if path else str(key))
    elif isinstance(value, (list, tuple, np.ndarray)):
        for index, item in enumerate(value):
            _refuse_non_finite(item, f"{path}[{index}]")
    elif isinstance(value, (float, np.floating)) and not math.isfinite(value):
        _fail(f"{path} must be a finite number, got {value}")


def _settings_json(settings):
    """The keyword arguments as a scene file without cylinders; width, height and spp
    go into its "image"."""
    if "cylinders" in settings:
        _fail("cylinders are given as the arrays base, top, radius, color and caps, not as a setting")
    settings = dict(settings)
    image = dict(settings.pop("image", None) or {})
    for key in ("width", "height", "spp"):
        if key in settings:
            image[key] = settings.pop(key)
    if image:
        settings["image"] = image
    _refuse_non_finite(settings, "")
    return json.dumps(settings, default=_plain, allow_nan=False)


class Scene:
    """A scene of capped cylinders, checked as `cylcast render` checks a scene file.

    Scene(base, top, radius, color=None, caps=None, **settings)

    base, top: N x 3 arrays of the axis' end points; radius: N values or one for all;
    color: N x 3 linear RGB in 0..1 (or one colour for all; default grey); caps: N
    booleans or one (default True; False: an open tube). Any dtype of numbers: float32
    and float64 arrays are read where they lie, whatever their strides, others are
    converted. A cylinder k of the arrays has the id k + 1 in the id AOV.

    settings: the scene file's other keys (docs/scene-format.md), such as
    camera=dict(eye=[0, 0, 10], target=[0, 0, 0], fov=40), lights=[dict(direction=[-1, -2, -1])],
    background=[1, 1, 1], ambient=0.2, shadows=False, image=dict(width=800, height=600, spp=4),
    and width=, height=, spp= for the image's. Without a camera the scene is framed.

    Raises ValueError naming the array, the row and the value, or the setting.
    """

    __slots__ = ("_native",)

    def __init__(self, base, top, radius, color=None, caps=None, **settings):
        base = _rows_of(base, "base", 3)
        rows = base.shape[0]
        arrays = (base, _rows_of(top, "top", 3), _column(radius, "radius", rows),
                  None if color is None else _rows_of(color, "color", 3, rows), _caps(caps, rows))
        self._native = _cylcast.Scene.from_arrays(*arrays, _settings_json(settings), _SOURCE)

    @classmethod
    def _of(cls, native):
        scene = cls.__new__(cls)
        scene._native = native
        return scene

    def __len__(self):
        return self._native.cylinder_count

    @property
    def width(self):
        """The image's width in pixels."""
        return self._native.width

    @property
    def height(self):
        """The image's height in pixels."""
        return self._native.height

    @property
    def warnings(self):
        """What the command line would warn about this valid scene (0-255 colours...)."""
        return self._native.warnings

    def __repr__(self):
        return f"<cylcast.Scene: {len(self)} cylinders, {self.width}x{self.height}>"


def load(path):
    """The scene of any file `cylcast render` reads: a scene file (.json), a molecule
    (.pdb, .ent, .cif, .mmcif, also .gz), a neuron (.swc) or a table of cylinders
    (.csv); an imported file gets the settings of docs/importers.md.

    Raises ValueError with the command line's message for a file it refuses.
    """
    return Scene._of(_cylcast.Scene.load(os.fspath(path)))


def _threads(threads):
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= 1024:
        raise ValueError(f"threads must be an integer from 1 to 1024, got {threads!r}")
    return int(threads)


def _device(device):
    if device is not None and (isinstance(device, bool) or not isinstance(device, (int, np.integer)) or device < 0):
        raise ValueError(f"device must be an index from `cylcast devices`, got {device!r}")
    return device


def render(scene, aov="color", backend="auto", threads=None, *, validate=False, device=None):
    """Render a Scene and return one AOV as a numpy array, row 0 at the top:

      "color":  float32 H x W x 3, linear RGB; H x W x 4 behind a transparent
                background, the fourth channel the alpha (each pixel's coverage),
                the colour not premultiplied;
      "id":     uint32 H x W, the cylinder's index + 1, 0 for the background;
      "depth":  float32 H x W, the distance from the eye (+inf for the background);
      "normal": float32 H x W x 3, the outward unit normal (0 for the background).

    backend: "auto" (Vulkan on a GPU, else the CPU backend), "vulkan" or "cpu"; the
    two give the same floats. threads: the CPU backend's (default: all cores).
    validate: the Khronos validation layer, any message of which fails the render.
    device: a Vulkan device index, as `cylcast devices` lists them.

    The GIL is released while it renders. Ctrl-C stops the render and raises
    KeyboardInterrupt; bad input raises ValueError, a failed render RuntimeError.
    """
    return _cylcast.render(scene._native, aov, backend, _threads(threads), validate, _device(device))


def _aov_of(image, aov):
    """The AOV an array holds: uint32 H x W ids, float H x W depths, H x W x 3 colours
    (or normals, which only `aov` can tell)."""
    if aov is not None:
        return aov
    if image.ndim == 2:
        return "id" if image.dtype.kind in "iu" else "depth"
    return "color"


def save(image, path, aov=None, preview=False):
    """Write an array of render() as `cylcast render -o PATH --aov AOV` writes it:
    .png (8-bit sRGB colour, RGB-coded ids, a grey ramp of depths, mapped normals) or
    .pfm (32-bit floats; not for ids). aov: "color", "id", "depth" or "normal"; by
    default told from the array (uint32 H x W: id, float H x W: depth, H x W x 3:
    color; give aov="normal" for normals). preview: false colours for ids, in a .png.

    The file appears whole or not at all (it is written beside PATH, then renamed).
    """
    image = np.asarray(image)
    aov = _aov_of(image, aov)
    channels = {"color": 3, "normal": 3, "depth": 1, "id": 1}.get(aov)  # _cylcast names a wrong aov
    rgba = aov == "color" and image.ndim == 3 and image.shape[2] == 4
    if channels == 1 and image.ndim != 2 or channels == 3 and not rgba and (image.ndim != 3 or image.shape[2] != 3):
        raise ValueError(f"a {aov} image must be H x W{' x 3' if channels == 3 else ''}"
                         f"{' (or x 4, with alpha)' if aov == 'color' else ''}, got shape {image.shape}")
    if aov == "id":
        if image.dtype.kind not in "iu" or image.size and (image.min() < 0 or image.max() > 0xFFFFFF):
            raise ValueError(f"an id image must hold integers from 0 to 2**24 - 1, got dtype {image.dtype}")
        image = np.ascontiguousarray(image, dtype=np.uint32)
    else:
        image = np.ascontiguousarray(image, dtype=np.float32)
    _cylcast.save(image, aov, os.fspath(path), preview)


def check(scene, tolerance="auto", threads=None, *, validate=False, device=None):
    """What `cylcast check` runs: the scene rendered with Vulkan and with the CPU
    backend, every AOV compared. Returns a dict:

      {"pass": bool, "tolerance": "exact" or "gpu", "cpu": "...", "vulkan": "...",
       "aovs": {"color": {"compared": n, "identical": n, "different": n,
                          "max_difference": x, "off_silhouette": n, "pass": bool},
                "id": {...}, "depth": {...}, "normal": {...}}}

    tolerance: "exact" (bit for bit), "gpu" (silhouettes and rounding may differ) or
    "auto" (exact on lavapipe, gpu on any other device). Raises RuntimeError where
    there is no Vulkan device.
    """
    return _cylcast.check(scene._native, tolerance, _threads(threads), validate, _device(device))
