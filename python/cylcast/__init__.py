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
RuntimeError, a missing file FileNotFoundError; Ctrl-C stops a render and raises
KeyboardInterrupt. What the command line warns of goes to the warnings module, as a
SceneWarning or a BackendWarning.
"""

import errno
import json
import math
import os
import warnings

import numpy as np

from . import _cylcast

__all__ = ["Scene", "Tubes", "load", "render", "save", "check", "srgb_to_linear", "linear_to_srgb",
           "SceneWarning", "BackendWarning", "__version__"]
__version__ = _cylcast.version()

_SOURCE = "cylcast.Scene"
_READ_IN_PLACE = (np.dtype(np.float32), np.dtype(np.float64))


class SceneWarning(UserWarning):
    """A valid scene that is most likely not what was meant (colours above 1, no
    cylinder in view...): the command line's "cylcast: warning:" lines about a scene."""


class BackendWarning(RuntimeWarning):
    """backend="auto" found no Vulkan device and rendered on the CPU."""


_WARNING_CLASSES = (SceneWarning, BackendWarning)  # by api::Warning::Kind


def _warn(lines):
    for kind, text in lines:
        warnings.warn(text, _WARNING_CLASSES[kind], stacklevel=3)


# IEC 61966-2-1 (sRGB): the linear segment below these, the 2.4 power above.
_SRGB_KNEE = 0.04045
_LINEAR_KNEE = 0.0031308


def srgb_to_linear(values):
    """sRGB values in [0, 1], such as a colormap's (matplotlib's viridis...), as the
    linear values cylcast's colours are: c / 12.92 up to 0.04045, ((c + 0.055) /
    1.055) ** 2.4 above (IEC 61966-2-1). Returns float64; raises ValueError for a value
    outside [0, 1]. Scene(..., color_space="srgb") applies it to the colour arrays."""
    c = np.asarray(values, dtype=np.float64)
    outside = ~((c >= 0) & (c <= 1))  # NaN included
    if outside.any():
        raise ValueError(f"sRGB values are from 0 to 1, got {c[outside].flat[0]}")
    power = ((np.maximum(c, _SRGB_KNEE) + 0.055) / 1.055) ** 2.4
    return np.where(c <= _SRGB_KNEE, c / 12.92, power)


def linear_to_srgb(values):
    """Linear values, such as render()'s colours, as sRGB in [0, 1] for a viewer that
    shows sRGB (matplotlib's imshow): clipped to [0, 1], then 12.92 l up to
    0.0031308, 1.055 l ** (1 / 2.4) - 0.055 above (IEC 61966-2-1), the formula save()
    encodes 8-bit PNGs with. Returns float64."""
    l = np.clip(np.asarray(values, dtype=np.float64), 0, 1)
    power = 1.055 * np.maximum(l, _LINEAR_KNEE) ** (1 / 2.4) - 0.055
    return np.where(l <= _LINEAR_KNEE, 12.92 * l, power)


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


# An end's number, api::End's: as the scene file's "caps" names them, or its booleans.
_ENDS = {"flat": 0, "round": 1, "none": 2}


def _end_codes(value, name, rows):
    """N x 2 End numbers (base, top): from names, booleans (True: flat, False: none) or
    numbers, a pair or one end standing for every row."""
    array = np.asarray(value)
    if array.dtype.kind in "US":
        codes = np.full(array.shape, -1.0)
        for end, code in _ENDS.items():
            codes[array == end] = code
        if (codes < 0).any():
            where = tuple(np.argwhere(codes < 0)[0])
            index = "".join(f"[{i}]" for i in where)
            _fail(f'{name}{index} must be "flat", "round" or "none", got {array[where]!r}')
        array = codes
    elif array.dtype == np.bool_:
        array = np.where(array, 0.0, 2.0)
    if array.shape in ((), (2,)):
        array = np.broadcast_to(array, (rows, 2))  # stride 0: nothing copied
    elif array.ndim != 2 or array.shape[1] != 2:
        _fail(f"{name} must be one end, a pair (base, top) or an N x 2 array of them, got shape {array.shape}")
    return _numbers(array, name)


def _offsets(value):
    """T + 1 offsets into the points: int64 or float arrays in place, other integers converted."""
    array = np.asarray(value)
    if array.ndim != 1:
        _fail(f"tubes.offsets must be a 1-dimensional array of T + 1 integers, got shape {array.shape}")
    if array.dtype.kind in "iu" and array.dtype != np.int64:
        return array.astype(np.int64)
    return array if array.dtype == np.int64 else _numbers(array, "tubes.offsets")


class Tubes:
    """Tubes through points, as a ragged array: Tubes(points, offsets, radius, color=None, caps="round")

    points: M x 3, every tube's points one after the other; offsets: T + 1 integers,
    tube t running through points[offsets[t]:offsets[t + 1]] (from the lengths of a
    ragged array, such as nibabel's streamlines, `np.concatenate([[0],
    np.cumsum(lengths)])`); radius: M values, one a point, or one
    for all; color: M x 3 (one a point), T x 3 (one a tube) or one colour for all;
    caps: "round", "flat" or "none", or a pair for every tube's (first, last) end.

    Each tube is drawn as the scene file's "tubes" (docs/scene-format.md): cones
    between consecutive points with round joints, one object for --outline and the
    object AOV. Its pieces follow the Scene's cylinders: with N cylinders the first
    tube's first piece has the id N + 1.
    """

    __slots__ = ("points", "offsets", "radius", "color", "caps")

    def __init__(self, points, offsets, radius, color=None, caps="round"):
        self.points = _rows_of(points, "tubes.points", 3)
        rows = self.points.shape[0]
        self.offsets = _offsets(offsets)
        self.radius = _column(radius, "tubes.radius", rows)
        self.color = None if color is None else _rows_of(color, "tubes.color", 3, rows)
        ends = _end_codes(caps, "tubes.caps", 1)[0]
        if not np.isin(ends, (0, 1, 2)).all():
            _fail(f'tubes.caps must be "flat", "round" or "none", or a pair of them, got {caps!r}')
        self.caps = (int(ends[0]), int(ends[1]))

    def __len__(self):
        return len(self.offsets) - 1

    def __repr__(self):
        return f"<cylcast.Tubes: {len(self)} tubes, {len(self.points)} points>"

    @classmethod
    def from_streamlines(cls, streamlines, radius=None, color="direction", caps="round"):
        """Tubes of tractography streamlines: nibabel's (`nib.streamlines.load(f).streamlines`,
        an ArraySequence, read in place when its points are one block) or any sequence of
        K x 3 arrays (joined into one, the copy the layout needs). radius: one value, one a
        point, or None for 1/1000 of the points' bounding-box diagonal, as `render` draws a
        .tck; color: "direction" for each segment's |dx|, |dy|, |dz| read as sRGB, as
        tractography viewers colour them, or any colour Tubes takes.
        """
        points, offsets = _ragged(streamlines)
        if radius is None:
            extent = points.max(axis=0) - points.min(axis=0) if len(points) else np.zeros(3)
            radius = 1e-3 * float(np.linalg.norm(extent)) or 1.0
        if isinstance(color, str) and color == "direction":
            color = _direction_colors(points, offsets)
        return cls(points, offsets, radius, color, caps)


def _ragged(streamlines):
    """(points, offsets) of a sequence of K x 3 arrays, without a copy for an ArraySequence
    whose streamlines lie one after the other in its buffer."""
    data, starts, lengths = (getattr(streamlines, a, None) for a in ("_data", "_offsets", "_lengths"))
    if data is not None and starts is not None and lengths is not None and len(lengths) > 0:
        offsets = np.concatenate([[0], np.cumsum(lengths, dtype=np.int64)])
        if np.array_equal(np.asarray(starts, np.int64), offsets[:-1]):
            return _rows_of(data[: offsets[-1]], "streamlines", 3), offsets
    lines = [_rows_of(s, "streamlines", 3) for s in streamlines]
    offsets = np.concatenate([[0], np.cumsum([len(s) for s in lines], dtype=np.int64)])
    points = np.concatenate(lines) if lines else np.zeros((0, 3))
    return points, offsets


def _direction_colors(points, offsets):
    """Each point's segment to the next, as a unit vector's |dx|, |dy|, |dz| read as sRGB
    (IEC 61966-2-1): what the .tck and .trk importers colour streamlines with."""
    d = np.abs(np.diff(points.astype(np.float64), axis=0, append=points[-1:] if len(points) else points))
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, length, out=np.zeros_like(d), where=length > 0)
    return np.where(d <= 0.04045, d / 12.92, ((d + 0.055) / 1.055) ** 2.4)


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


def _view(view, orthographic):
    """--view AZIMUTH,ELEVATION and --orthographic: (azimuth, elevation) or None, and a bool."""
    if not isinstance(orthographic, (bool, np.bool_)):
        _fail(f"orthographic must be True or False, got {orthographic!r}")
    if view is None:
        return None, bool(orthographic)
    angles = np.asarray(view)
    if angles.shape != (2,) or angles.dtype.kind not in "iuf":
        _fail(f"view must be (azimuth, elevation) in degrees, got {view!r}")
    return (float(angles[0]), float(angles[1])), bool(orthographic)


_COLOR_SPACES = ("linear", "srgb")


def _color_space(value):
    if not isinstance(value, str) or value not in _COLOR_SPACES:
        _fail(f'color_space must be "linear" or "srgb", got {value!r}')
    return value


def _linear_colors(color, name, color_space):
    """The colour array as the renderer reads it: linear, converted from sRGB on request."""
    if color is None or color_space == "linear":
        return color
    try:
        return srgb_to_linear(color)
    except ValueError as e:
        _fail(f"{name}: {e}")


class Scene:
    """A scene of capped cylinders, checked as `cylcast render` checks a scene file.

    Scene(base, top, radius, color=None, caps=None, top_radius=None, ends=None, tubes=None, *,
          view=None, orthographic=False, color_space="linear", **settings)

    base, top: N x 3 arrays of the axis' end points; radius: N values or one for all;
    color: N x 3 RGB in 0..1 (or one colour for all; default grey), linear unless
    color_space="srgb" says they are sRGB, as colormaps give them; caps: N
    booleans or one (default True; False: an open tube). Any dtype of numbers: float32
    and float64 arrays are read where they lie, whatever their strides, others are
    converted. A cylinder k of the arrays has the id k + 1 in the id AOV.

    top_radius: N values or one, the radius at the top: truncated cones from radius at
    the base (each >= 0, not both 0). ends: in place of caps, each end "flat", "round"
    or "none": one for all, a pair (base, top) for all, or N x 2 (names or the numbers
    0, 1, 2). Both ends round and base = top: a sphere.

    tubes: a Tubes, polylines with round joints, after the cylinders; base, top and
    radius may then be left out for a scene of tubes alone.

    view: (azimuth, elevation) in degrees, the eye orbited around the target as
    `--view AZ,EL` does; orthographic: a parallel projection, as `--orthographic`.
    Both apply to the framing of a scene without a camera, or to its camera.
    color_space: "linear" (the scene file's) or "srgb": the colour arrays (color and
    the tubes' color) are sRGB, converted by srgb_to_linear; the settings' colours
    (background, lights) stay linear, as in a scene file.

    settings: the scene file's other keys (docs/scene-format.md), such as
    camera=dict(eye=[0, 0, 10], target=[0, 0, 0], fov=40), lights=[dict(direction=[-1, -2, -1])],
    background=[1, 1, 1], ambient=0.2, shadows=False, image=dict(width=800, height=600, spp=4),
    and width=, height=, spp= for the image's. Without a camera the scene is framed.

    Raises ValueError naming the array, the row and the value, or the setting.
    """

    __slots__ = ("_native", "_view")

    def __init__(self, base=None, top=None, radius=None, color=None, caps=None, top_radius=None, ends=None,
                 tubes=None, *, view=None, orthographic=False, color_space="linear", **settings):
        if tubes is not None and not isinstance(tubes, Tubes):
            _fail(f"tubes must be a cylcast.Tubes, got {type(tubes).__name__}")
        self._view = _view(view, orthographic)
        color_space = _color_space(color_space)
        cylinders = [None] * 7
        if tubes is None or base is not None or top is not None or radius is not None:
            base = _rows_of(base, "base", 3)
            rows = base.shape[0]
            cylinders = [base, _rows_of(top, "top", 3), _column(radius, "radius", rows),
                         _linear_colors(None if color is None else _rows_of(color, "color", 3, rows), "color",
                                        color_space),
                         _caps(caps, rows),
                         None if top_radius is None else _column(top_radius, "top_radius", rows),
                         None if ends is None else _end_codes(ends, "ends", rows)]
        tube_arrays = [None] * 4 if tubes is None else [
            tubes.points, tubes.offsets, tubes.radius, _linear_colors(tubes.color, "tubes.color", color_space)]
        caps_of_tubes = (1, 1) if tubes is None else tubes.caps
        self._native = _cylcast.Scene.from_arrays(cylinders, tube_arrays, caps_of_tubes, _settings_json(settings),
                                                  _SOURCE)

    @classmethod
    def _of(cls, native, view):
        scene = cls.__new__(cls)
        scene._native = native
        scene._view = view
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
    def view(self):
        """(azimuth, elevation) the eye is orbited by, or None."""
        return self._view[0]

    @property
    def orthographic(self):
        """Whether the projection is parallel."""
        return self._view[1]

    @property
    def warnings(self):
        """What the command line would warn about this valid scene (0-255 colours...)."""
        return self._native.warnings

    def __repr__(self):
        return f"<cylcast.Scene: {len(self)} cylinders, {self.width}x{self.height}>"


def load(path, style=None, *, view=None, orthographic=False, streamline_radius=0, every=1, max_streamlines=0,
         color=None):
    """The scene of any file `cylcast render` reads: a scene file (.json), a molecule
    (.pdb, .ent, .cif, .mmcif, also .gz), a crystal (a coreCIF .cif), a neuron (.swc),
    a table of cylinders (.csv, .h5) or a tractogram (.tck, .trk); an imported file gets
    the settings of docs/importers.md. `style` draws a molecule as `render --style`
    does: "licorice" (round-ended half-bonds), "sticks" (flat-capped) or
    "ball-and-stick" (docs/molecules.md); None, as the command without --style:
    licorice for a molecule, ball-and-stick for a crystal. view, orthographic: as
    Scene's. A tractogram's streamlines are tubes as `render` draws them:
    `streamline_radius` in mm (0: 1/1000 of the bounding box's diagonal), every
    `every`-th point, an even sample of `max_streamlines` (0: all), and one linear
    `color` (R, G, B in [0, 1]) or, with None, the colours of their directions.

    Raises FileNotFoundError for a file that is not there, ValueError with the command
    line's message for a file it refuses.
    """
    path = os.fspath(path)
    view = _view(view, orthographic)
    tracts = _cylcast.StreamlineOptions()
    tracts.radius = _plain_number(streamline_radius, "streamline_radius")
    tracts.every = _whole(every, "every", 1)
    tracts.max_streamlines = _whole(max_streamlines, "max_streamlines", 0)
    if color is not None:
        tracts.color = tuple(float(c) for c in _rows_of(color, "color", 3, 1)[0])
    if not os.path.exists(path):
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), path)
    return Scene._of(_cylcast.Scene.load(path, style, tracts), view)


def _plain_number(value, name):
    try:
        return float(value)
    except (TypeError, ValueError):
        _fail(f"{name} must be a number, got {value!r}")


def _whole(value, name, least):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        _fail(f"{name} must be a whole number >= {least}, got {value!r}")
    return int(value)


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


def _outline(width, color):
    """--outline WIDTH and --outline-color R,G,B: (width, colour), or None for no outline."""
    if width is None or width is False:
        return None
    if width is True:
        width = 1
    if isinstance(width, (bool, np.bool_)) or not isinstance(width, (int, float, np.integer, np.floating)):
        raise ValueError(f"outline must be a width in pixels, got {width!r}")
    rgb = np.asarray(color, dtype=np.float64)
    if rgb.shape != (3,):
        raise ValueError(f"outline_color must be three numbers (linear RGB), got {color!r}")
    return float(width), tuple(float(c) for c in rgb)


def render(scene, aov="color", backend="auto", threads=None, *, validate=False, device=None, outline=None,
           outline_color=(0, 0, 0)):
    """Render a Scene and return one AOV as a numpy array, row 0 at the top:

      "color":  float32 H x W x 3, linear RGB; H x W x 4 behind a transparent
                background, the fourth channel the alpha (each pixel's coverage),
                the colour not premultiplied;
      "id":     uint32 H x W, the cylinder's index + 1, 0 for the background;
      "depth":  float32 H x W, the distance from the eye (+inf for the background);
      "normal": float32 H x W x 3, the outward unit normal (0 for the background);
      "object": uint32 H x W, the surface: the id of its first piece (the least id
                of a tube's pieces), a cylinder's own id where it is a piece of
                none, 0 for the background.

    backend: "auto" (Vulkan on a GPU, else the CPU backend), "vulkan" or "cpu"; the
    two give the same floats. threads: the CPU backend's (default: all cores).
    validate: the Khronos validation layer, any message of which fails the render.
    device: a Vulkan device index, as `cylcast devices` lists them. outline: lines
    this many pixels across (True: 1; at most 64) where the id or the depth jumps,
    drawn over the color AOV in outline_color (linear RGB), as `--outline` and
    `--outline-color`. The scene's view and orthographic apply.

    The GIL is released while it renders. Ctrl-C stops the render and raises
    KeyboardInterrupt; bad input raises ValueError, a failed render RuntimeError.
    What the command line would warn of is a SceneWarning (a likely mistake in the
    scene) or a BackendWarning (no Vulkan device: rendered on the CPU).
    """
    image, lines = _cylcast.render(scene._native, aov, backend, _threads(threads), validate, _device(device),
                                   *scene._view, _outline(outline, outline_color))
    _warn(lines)
    return image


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
    .pfm (32-bit floats; not for ids). aov: "color", "id", "depth", "normal" or "object"; by
    default told from the array (uint32 H x W: id, float H x W: depth, H x W x 3:
    color; give aov="normal" for normals, aov="object" for objects). preview: false
    colours for ids and objects, in a .png.

    A color image of floats is linear (render()'s); one of uint8 is 8-bit sRGB, such
    as a PNG reader gives, and a .png gets its very bytes. Other integer colours
    (uint16...) raise TypeError: the PNG written is 8-bit.

    The file appears whole or not at all (it is written beside PATH, then renamed).
    """
    image = np.asarray(image)
    aov = _aov_of(image, aov)
    channels = {"color": 3, "normal": 3, "depth": 1, "id": 1, "object": 1}.get(aov)  # _cylcast names a wrong aov
    rgba = aov == "color" and image.ndim == 3 and image.shape[2] == 4
    if channels == 1 and image.ndim != 2 or channels == 3 and not rgba and (image.ndim != 3 or image.shape[2] != 3):
        raise ValueError(f"a {aov} image must be H x W{' x 3' if channels == 3 else ''}"
                         f"{' (or x 4, with alpha)' if aov == 'color' else ''}, got shape {image.shape}")
    if aov in ("id", "object"):
        if image.dtype.kind not in "iu" or image.size and (image.min() < 0 or image.max() > 0xFFFFFF):
            raise ValueError(f"an {aov} image must hold integers from 0 to 2**24 - 1, got dtype {image.dtype}")
        image = np.ascontiguousarray(image, dtype=np.uint32)
    elif aov == "color" and image.dtype.kind != "f":
        image = _linear_of_bytes(image)
    else:
        image = np.ascontiguousarray(image, dtype=np.float32)
    _cylcast.save(image, aov, os.fspath(path), preview)


def _linear_of_bytes(image):
    """An 8-bit sRGB colour image as the linear floats that encode back to its bytes (the
    alpha, a fourth channel, is linear already)."""
    if image.dtype != np.uint8:
        raise TypeError(f"a color image holds floats (linear RGB, as render() returns it) or uint8 "
                        f"(8-bit sRGB), got dtype {image.dtype}; the PNG written is 8-bit")
    values = image / 255.0
    values[..., :3] = srgb_to_linear(values[..., :3])
    return np.ascontiguousarray(values, dtype=np.float32)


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
    result, lines = _cylcast.check(scene._native, tolerance, _threads(threads), validate, _device(device),
                                   *scene._view)
    _warn(lines)
    return result
