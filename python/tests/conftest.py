# The Python tests render as the C++ tests do (tests/test_main.cpp): with lavapipe,
# whatever GPU the machine has, and the Khronos validation layer, any message of
# which fails the render (CYLCAST_VALIDATE=1, read by the module and the CLI alike).
import os
import subprocess

import numpy as np
import pytest

os.environ["VK_DRIVER_FILES"] = f"/usr/share/vulkan/icd.d/lvp_icd.{os.uname().machine}.json"
os.environ["CYLCAST_VALIDATE"] = "1"


def helix(n=24, dtype=np.float64):
    """n cylinders along a helix, each a colour of its own, as arrays."""
    t = np.linspace(0, 3 * np.pi, n + 1)
    points = np.stack([np.cos(t), t / 4, np.sin(t)], axis=1).astype(dtype)
    color = np.stack([np.linspace(0.1, 0.9, n), np.full(n, 0.4), np.linspace(0.9, 0.1, n)], axis=1).astype(dtype)
    return points[:-1], points[1:], np.full(n, 0.15, dtype=dtype), color


SETTINGS = dict(camera=dict(eye=[0.5, 1.5, 7], target=[0, 1.2, 0], fov=40), width=64, height=48, spp=2,
                lights=[dict(direction=[-1, -2, -1]), dict(direction=[1, -0.5, -1], color=[0.3, 0.3, 0.4])],
                background=[0.1, 0.1, 0.1])


@pytest.fixture
def cli():
    """Runs the cylcast binary; fails the test on a non-zero exit."""
    binary = os.environ["CYLCAST_BINARY"]

    def run(*args):
        result = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
        return result

    return run


def read_pfm(path):
    """A PFM as cylcast writes it: little-endian floats, bottom row first."""
    with open(path, "rb") as f:
        magic, size, scale = f.readline(), f.readline(), f.readline()
        width, height = map(int, size.split())
        assert float(scale) < 0
        channels = 3 if magic.strip() == b"PF" else 1
        data = np.frombuffer(f.read(), dtype="<f4").reshape(height, width, channels)[::-1]
    return data[:, :, 0] if channels == 1 else data
