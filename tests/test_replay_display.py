"""The replay viewer opened for real (issue 27 item 7): ``python -m benchmarks.replay RUN_DIR``
in a virtual display (Xvfb, started by the test), its first frames shown, its keys driven
through the X server with xdotool (space: pause; right: one frame on), then its window closed
by the viewer's own ``close()`` (after a frame, in its loop's thread) and the command ending
with exit code 0. Skipped, with the
reason, where Xvfb is missing."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(shutil.which("Xvfb") is None,
                                reason="Xvfb is not installed (Debian: apt-get install xvfb)")

#: benchmarks.viz.replay.main with the viewer's handle wrapped: after a frame's sync, in the
#: viewer loop's own thread, the handle is closed once the file argv[2] exists
_DRIVER = """
import os, sys
import mujoco.viewer
from benchmarks.viz import replay

real = mujoco.viewer.launch_passive


class Closing:
    def __init__(self, handle):
        self.handle = handle

    def __getattr__(self, name):
        return getattr(self.handle, name)

    def __enter__(self):
        self.handle.__enter__()
        return self

    def __exit__(self, *exc):
        return self.handle.__exit__(*exc)

    def sync(self):
        self.handle.sync()
        if os.path.exists(sys.argv[2]):
            self.handle.close()


mujoco.viewer.launch_passive = lambda *a, **k: Closing(real(*a, **k))
sys.exit(replay.main([sys.argv[1]]))
"""


@pytest.fixture
def display():
    """An Xvfb server on a free display number: its DISPLAY value; stopped afterwards."""
    n = next(n for n in range(90, 200) if not Path(f"/tmp/.X{n}-lock").exists())
    proc = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1024x768x24", "-nolisten",
                             "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while not Path(f"/tmp/.X11-unix/X{n}").exists():
            assert proc.poll() is None and time.monotonic() - t0 < 20, "Xvfb did not start"
            time.sleep(0.1)
        yield f":{n}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A 0.5 s run recorded at 20 frames/s (10 frames)."""
    d = tmp_path_factory.mktemp("rec")
    r = subprocess.run([sys.executable, "-m", "benchmarks.run", "controller=standard",
                        "scenario=short", "scenario.duration=0.5", "scenario.transient=0.2",
                        "sim.video_fps=20", "quiet=true", f"hydra.run.dir={d}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return d


def _lines(proc, out: list[str]) -> None:
    for line in proc.stdout:
        out.append(line.rstrip("\n"))


def _wait_for(out: list[str], text: str, timeout: float = 60.0) -> str:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        hit = next((ln for ln in list(out) if text in ln), None)
        if hit is not None:
            return hit
        time.sleep(0.05)
    raise AssertionError(f"{text!r} not printed in {timeout} s: {out[-5:]}")


def test_replay_opens_plays_takes_keys_and_closes(display, recorded, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "WAYLAND_DISPLAY")}
    env.update(DISPLAY=display, PYTHONPATH=str(ROOT))
    stop = tmp_path / "close"
    with subprocess.Popen([sys.executable, "-c", _DRIVER, str(recorded), str(stop)],
                          cwd=ROOT, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as proc:
        _drive(proc, stop, env)


def _drive(proc, stop: Path, env: dict) -> None:
    """Watch the viewer's lines, press its keys (X server of ``env``'s DISPLAY), close it;
    kill it if anything fails."""
    out: list[str] = []
    reader = threading.Thread(target=_lines, args=(proc, out), daemon=True)
    reader.start()
    try:
        _wait_for(out, "space: play/pause")
        assert _wait_for(out, "frame 1/10").startswith("t =   0.000 s")
        if shutil.which("xdotool"):
            xenv = dict(env)
            win = subprocess.run(["xdotool", "search", "--sync", "--name", "MuJoCo"],
                                 env=xenv, capture_output=True, text=True, timeout=30
                                 ).stdout.split()[0]
            subprocess.run(["xdotool", "windowfocus", "--sync", win], env=xenv, timeout=30,
                           check=True)
            subprocess.run(["xdotool", "key", "space"], env=xenv, timeout=30, check=True)
            paused = _wait_for(out, "(paused)")
            frame = int(paused.split("frame ")[1].split("/")[0])
            subprocess.run(["xdotool", "key", "Right"], env=xenv, timeout=30, check=True)
            moved = _wait_for(out, f"frame {frame + 1}/10")
            assert moved.endswith("(paused)")
        stop.touch()
        assert proc.wait(timeout=60) == 0, proc.stderr.read()[-2000:]
        reader.join(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
