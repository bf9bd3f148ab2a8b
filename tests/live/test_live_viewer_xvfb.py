"""The windowed path: ``cocarry live --viewer`` in a real MuJoCo viewer under Xvfb.

Xvfb is installed from the Debian packages if it is missing (``apt-get install -y
xvfb``); if it cannot be, the test fails: the windowed path must be checked, not skipped.
A script drags the object 0.15 m to the robot's left through the viewer's own
perturbation (``Handle.perturb``, applied by ``Handle.sync``); the wrists must feel it.
"""

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from cocarry.run.record import read_log

ROOT = Path(__file__).resolve().parents[2]
DRAG_START_S, DRAG_S = 1.0, 1.5
SCRIPT = f"""description = "stand still, then drag the object to the left"
[[inputs]]
time_s = {DRAG_START_S}
action = "drag"
body = "object"
offset_m = [0.0, 0.15, 0.0]
duration_s = {DRAG_S}
"""


def _xvfb() -> str:
    found = shutil.which("Xvfb")
    if found is None:
        apt = ["apt-get", "install", "-y", "-q", "xvfb"]
        done = subprocess.run(apt, capture_output=True, text=True, timeout=600, check=False)
        found = shutil.which("Xvfb")
        if found is None:
            pytest.fail(f"Xvfb is not installed and apt-get could not install it: {done.stderr}")
    return found


@pytest.fixture(scope="module")
def display() -> Iterator[str]:
    xvfb = _xvfb()
    number = next(n for n in range(90, 130) if not Path(f"/tmp/.X11-unix/X{n}").exists())
    server = subprocess.Popen(
        [xvfb, f":{number}", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 10.0
        while not Path(f"/tmp/.X11-unix/X{number}").exists():
            if server.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"Xvfb :{number} did not start")
            time.sleep(0.1)
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_the_viewer_runs_the_live_loop_and_the_wrists_feel_a_drag(
    display: str, tmp_path: Path
) -> None:
    script = tmp_path / "drag.toml"
    script.write_text(SCRIPT)
    out = tmp_path / "out"
    env = dict(os.environ, DISPLAY=display, MUJOCO_GL="glfw", PYTHONPATH=str(ROOT))
    env["OPENBLAS_NUM_THREADS"] = "1"
    command = [sys.executable, "-m", "cocarry", "live", "stretcher", "--short"]
    command += ["--script", str(script), "--viewer", "--duration", "8.5", "--out", str(out)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert "real time (throttled)" in done.stdout, done.stdout + done.stderr
    assert (out / "summary.json").is_file()
    s = read_log(out / "log")
    carry_start = next(
        r["time_s"]
        for r in json.loads((out / "fsm_log.json").read_text())
        if r["target"] == "hold_stand"
    )
    t = s.array("t") - carry_start
    f_y = s.array("hand_left_world")[:, 1] + s.array("hand_right_world")[:, 1]
    before = f_y[(t > 0.0) & (t < DRAG_START_S)]
    during = f_y[(t > DRAG_START_S + 0.1) & (t < DRAG_START_S + DRAG_S)]
    assert before.size and during.size, "the run ended before the drag"
    # the drag pulls about 20 N (0.15 m at the viewer's stiffness on the 1.3 kg stretcher)
    assert abs(np.mean(before)) < 2.0
    assert np.mean(during) > 5.0 + np.mean(before)
