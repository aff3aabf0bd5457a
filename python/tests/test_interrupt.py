# Ctrl-C during a render: SIGINT, sent to this process while the render runs on
# another thread with the GIL released, stops it and raises KeyboardInterrupt.
import inspect
import os
import signal
import subprocess
import sys
import threading

import pytest

import cylcast
from conftest import helix

def native_call_line():
    """The line of cylcast.render that calls into the module."""
    lines, first = inspect.getsourcelines(cylcast.render)
    return first + next(i for i, line in enumerate(lines) if "_cylcast.render(" in line)


def thread_count():
    return len(os.listdir("/proc/self/task"))


def interrupt_once_rendering(done, threads_before):
    """One SIGINT to this process, once the main thread is in the native render: at
    the call's line, and with the module's render thread started, which only the
    native call starts (a signal before it would stop the Python code around it)."""
    main, line = threading.main_thread().ident, native_call_line()
    while not done.is_set():
        frame = sys._current_frames().get(main)
        in_call = frame is not None and frame.f_code is cylcast.render.__code__ and frame.f_lineno == line
        if in_call and thread_count() > threads_before:
            os.kill(os.getpid(), signal.SIGINT)
            return
        done.wait(0.01)


def test_ctrl_c_stops_a_long_render():
    # 2048 x 2048 pixels of 2048 samples: many minutes on any CPU, were it not stopped.
    scene = cylcast.Scene(*helix(200), width=2048, height=2048, spp=2048)
    done = threading.Event()
    sender = threading.Thread(target=interrupt_once_rendering, args=(done, thread_count() + 1))
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt) as error:
            cylcast.render(scene, backend="cpu")
    finally:
        done.set()
        sender.join()
    # The render was stopped, and said so, from the native call.
    assert str(error.value) == "the render was stopped"
    last = error.traceback[-1]
    assert last.frame.code.raw is cylcast.render.__code__ and last.lineno + 1 == native_call_line()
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
