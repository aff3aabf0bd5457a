# The module as a notebook uses it: the README's example as written, sRGB colours, the
# command line's views and outlines, its warnings as Python warnings, integer images
# saved as they are, a missing file as Python names one, and the install's hint.
import errno
import os
import pathlib
import re
import struct
import subprocess
import sys
import warnings
import zlib

import numpy as np
import pytest

import cylcast
from conftest import SETTINGS, helix, read_pfm
from test_render import same_bits, scene_file

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ["CYLCAST_BINARY"]).parent


def paeth(left, up, corner):
    estimate = left + up - corner
    a, b, c = abs(estimate - left), abs(estimate - up), abs(estimate - corner)
    return left if a <= b and a <= c else up if b <= c else corner


def unfilter(kind, row, previous, channels):
    """One row of a PNG's samples from its filtered bytes (PNG specification, section 9)."""
    out = bytearray(row)
    for i in range(len(out)):
        left = out[i - channels] if i >= channels else 0
        corner = previous[i - channels] if i >= channels else 0
        predictor = (0, left, previous[i], (left + previous[i]) // 2, paeth(left, previous[i], corner))[kind]
        out[i] = (out[i] + predictor) & 0xFF
    return out


def read_png(path):
    """An 8-bit RGB or RGBA PNG without interlacing, as cylcast writes them: uint8 H x W x C."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, compressed, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        header = struct.unpack(">IIBBBBB", body) if kind == b"IHDR" else header
        compressed += body if kind == b"IDAT" else b""
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    assert depth == 8 and colour in (2, 6) and interlace == 0
    channels = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(compressed), width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        previous = unfilter(line[0], line[1:], previous, channels)
        rows.append(bytes(previous))
    return np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(height, width, channels)


def readme_example():
    section = (ROOT / "README.md").read_text().split("## As a library: Python", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_example_runs_as_written(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(readme_example(), "README.md", "exec"), {})
    header = (tmp_path / "helix.png").read_bytes()[:24]
    assert header[12:16] == b"IHDR" and struct.unpack(">II", header[16:24]) == (640, 480)


def test_srgb_to_linear_gives_the_standard_values():
    # IEC 61966-2-1's knee, 8-bit 128 (0.2158605) and 0.5 (0.2140411), to 12 digits.
    c = np.array([0, 0.04045, 128 / 255, 0.5, 1])
    expected = [0, 0.04045 / 12.92, 0.215860500113899, 0.214041140482232, 1]
    assert np.allclose(cylcast.srgb_to_linear(c), expected, rtol=1e-12, atol=0)
    assert np.allclose(cylcast.linear_to_srgb(0.5), 0.735356983052449, rtol=1e-12, atol=0)
    levels = np.arange(256) / 255
    assert np.allclose(cylcast.linear_to_srgb(cylcast.srgb_to_linear(levels)), levels, rtol=0, atol=1e-12)
    # The pieces change at 0.04045, where both are 0.0031308 (the standard's rounded
    # constants leave a rise of 2.3e-9 there, not a fall).
    below, above = cylcast.srgb_to_linear([0.04045, np.nextafter(0.04045, 1)])
    assert below < above and abs(below - 0.0031308) < 1e-8 and abs(above - 0.0031308) < 1e-8
    assert cylcast.srgb_to_linear(0.04045) == 0.04045 / 12.92
    with pytest.raises(ValueError, match=r"^sRGB values are from 0 to 1, got 1\.5$"):
        cylcast.srgb_to_linear([0.5, 1.5])


def test_srgb_colours_render_as_their_linear_values():
    base, top, radius, _ = helix()
    srgb = np.stack([np.linspace(0, 1, len(base)), np.full(len(base), 0.5), np.linspace(1, 0.2, len(base))], axis=1)
    linear = cylcast.render(cylcast.Scene(base, top, radius, cylcast.srgb_to_linear(srgb), **SETTINGS), backend="cpu")
    converted = cylcast.render(cylcast.Scene(base, top, radius, srgb, color_space="srgb", **SETTINGS), backend="cpu")
    as_given = cylcast.render(cylcast.Scene(base, top, radius, srgb, **SETTINGS), backend="cpu")
    assert same_bits(converted, linear) and not same_bits(as_given, linear)
    points = np.concatenate([base, top[-1:]])
    tubes = cylcast.Tubes(points, [0, len(points)], 0.1, np.full((len(points), 3), 0.5))
    grey = cylcast.render(cylcast.Scene(tubes=tubes, color_space="srgb", **SETTINGS), backend="cpu")
    linear_tubes = cylcast.Tubes(points, [0, len(points)], 0.1, np.full((len(points), 3), 0.214041140482232))
    assert same_bits(grey, cylcast.render(cylcast.Scene(tubes=linear_tubes, **SETTINGS), backend="cpu"))
    with pytest.raises(ValueError, match=r'^cylcast.Scene: color_space must be "linear" or "srgb", got \'sRGB\'$'):
        cylcast.Scene(base, top, radius, srgb, color_space="sRGB")
    with pytest.raises(ValueError, match=r"^cylcast.Scene: color: sRGB values are from 0 to 1, got 2\.0$"):
        cylcast.Scene(base, top, radius, [2, 0, 0], color_space="srgb")


def test_view_orthographic_and_outline_are_the_clis(tmp_path, cli):
    settings = dict(width=48, height=36)
    path = scene_file(tmp_path / "framed.json", *helix(), spp=1, **settings)
    cli("render", path, "-o", tmp_path / "cli.pfm", "--backend", "cpu", "--quiet", "--view", "30,20",
        "--orthographic", "--outline", "2", "--outline-color", "1,0,0")
    scene = cylcast.Scene(*helix(), view=(30, 20), orthographic=True, **settings)
    assert scene.view == (30, 20) and scene.orthographic
    image = cylcast.render(scene, backend="cpu", outline=2, outline_color=(1, 0, 0))
    assert same_bits(image, read_pfm(tmp_path / "cli.pfm"))
    loaded = cylcast.load(path, view=(30, 20), orthographic=True)
    assert same_bits(cylcast.render(loaded, backend="cpu", outline=2, outline_color=(1, 0, 0)), image)
    plain = cylcast.render(cylcast.Scene(*helix(), **settings), backend="cpu", outline=2, outline_color=(1, 0, 0))
    assert not same_bits(plain, image)
    with pytest.raises(ValueError, match=r"^an outline draws on the color AOV only$"):
        cylcast.render(scene, aov="depth", backend="cpu", outline=1)
    with pytest.raises(ValueError, match=r"^cylcast.Scene: view must be \(azimuth, elevation\) in degrees, got 30$"):
        cylcast.Scene(*helix(), view=30)


def cli_warnings(stderr):
    return [line.removeprefix("cylcast: warning: ") for line in stderr.splitlines()
            if line.startswith("cylcast: warning: ")]


def test_warnings_go_to_the_warnings_module(tmp_path, cli, capfd):
    base, top, radius, _ = helix()
    color = np.full((len(base), 3), [200.0, 100, 50])
    scene = cylcast.Scene(base, top, radius, color, **SETTINGS)
    with pytest.warns(cylcast.SceneWarning) as caught:
        cylcast.render(scene, backend="cpu")
    text = ("cylcast.Scene: every cylinder's color has a component above 1: colours are linear, from 0 to 1 "
            "(0-255 values? divide them by 255)")
    assert [str(w.message) for w in caught] == [text]
    assert caught[0].filename == __file__  # the caller's line
    assert capfd.readouterr().err == ""
    with pytest.warns(cylcast.SceneWarning) as caught:
        cylcast.check(scene)
    assert [str(w.message) for w in caught] == [text]
    path = scene_file(tmp_path / "bright.json", base, top, radius, color, **SETTINGS)
    assert cli_warnings(cli("render", path, "-o", tmp_path / "bright.png", "--backend", "cpu").stderr) == [
        text.replace("cylcast.Scene", str(path))]


def test_no_vulkan_device_is_a_backend_warning(tmp_path, cli):
    env = dict(os.environ, VK_DRIVER_FILES=str(tmp_path / "none.json"), VK_ICD_FILENAMES=str(tmp_path / "none.json"))
    script = ("import warnings, cylcast\n"
              "with warnings.catch_warnings(record=True) as caught:\n"
              "    warnings.simplefilter('always')\n"
              "    cylcast.render(cylcast.Scene([[0, 0, 0]], [[0, 1, 0]], 0.5, width=8, height=8))\n"
              "for w in caught: print(w.category.__name__, w.message, sep=': ')\n")
    python = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    scene = tmp_path / "one.json"
    scene.write_text('{"cylinders": [{"base": [0, 0, 0], "top": [0, 1, 0], "radius": 0.5}], '
                     '"image": {"width": 8, "height": 8}}')
    binary = os.environ["CYLCAST_BINARY"]
    command = subprocess.run([binary, "render", scene, "-o", tmp_path / "one.png"], env=env, capture_output=True,
                             text=True, check=True)
    expected = [f"BackendWarning: {line}" for line in cli_warnings(command.stderr)]
    assert expected and python.stdout.splitlines() == expected
    assert python.stderr == ""


def test_uint8_images_are_saved_as_their_bytes(tmp_path):
    levels = np.arange(256, dtype=np.uint8).reshape(16, 16)
    rgb = np.stack([levels, levels.T, 255 - levels], axis=2)
    cylcast.save(rgb, tmp_path / "rgb.png")
    assert np.array_equal(read_png(tmp_path / "rgb.png"), rgb)
    rgba = np.concatenate([rgb, levels[:, :, None]], axis=2)
    cylcast.save(rgba, tmp_path / "rgba.png")
    assert np.array_equal(read_png(tmp_path / "rgba.png"), rgba)
    cylcast.save(rgb, tmp_path / "rgb.pfm")
    linear = cylcast.srgb_to_linear(rgb / 255).astype(np.float32)
    assert np.array_equal(read_pfm(tmp_path / "rgb.pfm"), linear)


def test_other_integer_colour_images_are_refused(tmp_path):
    message = (r"^a color image holds floats \(linear RGB, as render\(\) returns it\) or uint8 \(8-bit sRGB\), "
               r"got dtype uint16; the PNG written is 8-bit$")
    with pytest.raises(TypeError, match=message):
        cylcast.save(np.zeros((4, 4, 3), dtype=np.uint16), tmp_path / "wide.png")
    assert not (tmp_path / "wide.png").exists()


def test_a_missing_file_is_file_not_found(tmp_path):
    missing = tmp_path / "missing.pdb"
    with pytest.raises(FileNotFoundError) as raised:
        cylcast.load(missing)
    assert raised.value.errno == errno.ENOENT and raised.value.filename == str(missing)


def test_install_names_the_python_to_use(tmp_path):
    """Another python3 first on PATH that cannot import the module: install.sh says how."""
    fake = tmp_path / "bin" / "python3"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\nexit 1\n")
    fake.chmod(0o755)
    prefix = tmp_path / "prefix"
    env = dict(os.environ, CYLCAST_BUILD=str(BUILD), PATH=f"{fake.parent}:{os.environ['PATH']}")
    env.pop("PYTHONPATH", None)
    run = subprocess.run(["sh", ROOT / "scripts" / "install.sh", prefix], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    (package,) = prefix.glob("**/cylcast/__init__.py")
    site = package.parent.parent
    version = "%d.%d" % sys.version_info[:2]
    assert run.stderr == (
        f"install.sh: python3 on PATH ({fake}) cannot import cylcast, which is built for {sys.executable} "
        f"(Python {version}) and installed in {site}.\n"
        f"install.sh: set PYTHONPATH={site} for {sys.executable} or another Python {version} with numpy.\n")
    imported = subprocess.run([sys.executable, "-c", "import cylcast; print(cylcast.__file__)"],
                              env=dict(env, PYTHONPATH=str(site)), capture_output=True, text=True, check=True)
    assert imported.stdout.strip() == str(package)
