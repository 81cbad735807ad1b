"""Replay a recorded run in MuJoCo's interactive viewer: ``python -m benchmarks.replay RUN_DIR``.

Plays ``RUN_DIR/frames.npz`` (a run with ``sim.video_fps > 0``) in the passive viewer
(``mujoco.viewer.launch_passive``) with the same decorations as ``benchmarks.viz.render`` (ghost
reference, trails, thruster arrows); it never re-simulates. Keys (``key_callback``):

- ``space``: play / pause;  ``right`` / ``left``: one frame forward / back (pauses);
- ``up`` / ``down``: 10 frames forward / back; ``home`` / ``end``: first / last frame;
- ``=`` / ``-``: playback twice / half as fast; ``L``: loop on / off (default on).

The time, frame and speed are printed on the terminal when they change by a key. Needs a
display (and MuJoCo's GLFW backend: ``MUJOCO_GL`` unset or ``glfw``); without one it stops with
one line, ``vmsctl: error: ...``, exit code 2 (``benchmarks.viz.render`` makes a video headless).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time

from vmsctl.errors import VmsctlError

__all__ = ["main", "ReplayError", "Player", "check_display"]

KEY_SPACE, KEY_RIGHT, KEY_LEFT, KEY_DOWN, KEY_UP = 32, 262, 263, 264, 265
KEY_HOME, KEY_END, KEY_EQUAL, KEY_MINUS, KEY_L = 268, 269, 61, 45, 76


class ReplayError(VmsctlError, RuntimeError):
    """No display (or no GLFW backend) for the interactive viewer."""


def check_display(environ=None) -> None:
    """ReplayError (one line) where the interactive viewer cannot open a window."""
    env = os.environ if environ is None else environ
    gl = env.get("MUJOCO_GL", "").strip().lower()
    if gl not in ("", "glfw"):
        raise ReplayError(f"benchmarks.replay needs MuJoCo's GLFW backend for its window, but "
                          f"MUJOCO_GL={gl!r}; unset it (or use python -m benchmarks.render "
                          "RUN_DIR for a video)")
    if sys.platform.startswith("linux") and not (env.get("DISPLAY") or
                                                 env.get("WAYLAND_DISPLAY")):
        raise ReplayError("benchmarks.replay needs a display (neither DISPLAY nor "
                          "WAYLAND_DISPLAY is set); headless, make a video instead: "
                          "python -m benchmarks.render RUN_DIR")


class Player:
    """The playback state the keys change (frame index, playing, speed, loop); thread-safe."""

    def __init__(self, n: int, fps: float):
        self.n, self.fps = n, fps
        self.i, self.playing, self.speed, self.loop = 0, True, 1.0, True
        self.lock = threading.Lock()
        self.changed = True

    def key(self, code: int) -> None:
        with self.lock:
            step = {KEY_RIGHT: 1, KEY_LEFT: -1, KEY_UP: 10, KEY_DOWN: -10}.get(code)
            if code == KEY_SPACE:
                self.playing = not self.playing
            elif step is not None:
                self.playing = False
                self.i = min(max(self.i + step, 0), self.n - 1)
            elif code == KEY_HOME:
                self.i = 0
            elif code == KEY_END:
                self.i = self.n - 1
            elif code == KEY_EQUAL:
                self.speed *= 2
            elif code == KEY_MINUS:
                self.speed /= 2
            elif code == KEY_L:
                self.loop = not self.loop
            else:
                return
            self.changed = True

    def advance(self, wall_dt: float) -> None:
        """Move on by ``wall_dt`` seconds of wall time (when playing)."""
        with self.lock:
            if not self.playing:
                return
            self._acc = getattr(self, "_acc", 0.0) + wall_dt * self.speed * self.fps
            k, self._acc = int(self._acc), self._acc - int(self._acc)
            if k:
                j = self.i + k
                self.i = j % self.n if self.loop else min(j, self.n - 1)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.replay",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a run's output dir recorded with sim.video_fps > 0")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed (x real time)")
    a = p.parse_args(argv)
    from benchmarks.run import error_message

    try:
        from vmsctl.sim import recording

        rec = recording.load(a.dir)
        check_display()
        _replay(rec, a.speed)
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr, flush=True)
        return 2
    return 0


def _replay(rec, speed: float) -> None:
    import mujoco

    from benchmarks.viz import playback as pb

    model = pb.render_model(rec, 640, 480)
    data = mujoco.MjData(model)
    ee_path = pb.ee_positions(model, rec)
    player = Player(rec.n, float(rec.meta["fps"]))
    player.speed = speed
    style = pb.Style()
    before = set(threading.enumerate())
    try:
        import mujoco.viewer

        viewer = mujoco.viewer.launch_passive(model, data, key_callback=player.key,
                                              show_left_ui=False, show_right_ui=False)
    except Exception as exc:
        raise ReplayError(f"cannot open MuJoCo's viewer ({type(exc).__name__}: "
                          f"{str(exc).strip().splitlines()[0] if str(exc).strip() else ''}); "
                          "headless, use python -m benchmarks.render RUN_DIR") from None
    print("space: play/pause  left/right: -/+1 frame  down/up: -/+10  home/end  "
          "-/=: slower/faster  L: loop", flush=True)
    with viewer:
        cam = pb.auto_camera([model], [rec], 4 / 3, -120.0, -25.0)
        viewer.cam.lookat[:], viewer.cam.distance = cam.lookat, cam.distance
        viewer.cam.azimuth, viewer.cam.elevation = cam.azimuth, cam.elevation
        last = time.perf_counter()
        while viewer.is_running():
            now = time.perf_counter()
            player.advance(now - last)
            last = now
            with player.lock:
                i, changed, player.changed = player.i, player.changed, False
            with viewer.lock():
                pb.set_frame(model, data, rec, i)
                viewer.user_scn.ngeom = 0
                pb.decorate(viewer.user_scn, model, data, rec, i, style, ee_path)
            viewer.sync()
            if changed:
                print(f"t = {rec.t[i]:7.3f} s  frame {i + 1}/{rec.n}  speed x{player.speed:g}"
                      f"{'' if player.playing else '  (paused)'}", flush=True)
            time.sleep(1.0 / 60)
    # the viewer's window thread still tears its window down after close: wait for it, or
    # GLFW's terminate at the interpreter's exit races it (a segfault under Xvfb, 2 in 6)
    for thread in set(threading.enumerate()) - before:
        thread.join(timeout=10)


if __name__ == "__main__":
    sys.exit(main())
