# Ctrl-C during a render: SIGINT, sent to this process while the render runs on
# another thread with the GIL released, stops it and raises KeyboardInterrupt.
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import cylcast
from conftest import helix

RENDER = os.path.join(os.path.dirname(cylcast.__file__), "__init__.py")


def main_thread_in_render():
    frame = sys._current_frames().get(threading.main_thread().ident)
    return frame is not None and frame.f_code.co_name == "render" and frame.f_code.co_filename == RENDER


def interrupt_once_rendering(done):
    """SIGINT to this process, again and again, once the main thread is in render()."""
    while not done.is_set() and not main_thread_in_render():
        done.wait(0.01)
    while not done.wait(0.2):
        os.kill(os.getpid(), signal.SIGINT)


def test_ctrl_c_stops_a_long_render():
    # 2048 x 2048 pixels of 2048 samples: many minutes on any CPU, were it not stopped.
    scene = cylcast.Scene(*helix(200), width=2048, height=2048, spp=2048)
    done = threading.Event()
    sender = threading.Thread(target=interrupt_once_rendering, args=(done,))
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt) as error:
            cylcast.render(scene, backend="cpu")
    finally:
        done.set()
        sender.join()
    # Raised by the render itself, not by Python between two lines of the test.
    assert error.traceback[-1].frame.code.name == "render"
    # The module works on after it.
    small = cylcast.Scene(*helix(), width=16, height=12)
    assert cylcast.render(small, backend="cpu").shape == (12, 16, 3)


def test_a_vulkan_failure_raises_runtime_error():
    code = ("import cylcast, numpy as np\n"
            "scene = cylcast.Scene(np.zeros((1, 3)), np.ones((1, 3)), 0.5, width=8, height=8)\n"
            "try:\n    cylcast.render(scene, backend='vulkan')\n"
            "except RuntimeError as e:\n    print('RuntimeError:', e)\n")
    env = dict(os.environ, VK_DRIVER_FILES="/nonexistent/icd.json")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("RuntimeError: "), result.stdout
