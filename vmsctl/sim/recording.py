"""Frames for playback: the state of a run at a video frame rate (``sim.video_fps``).

A :class:`FrameRecorder` copies ``qpos`` at the start of the steps nearest to the frame times
j / fps (j = 0, 1, ...), at the step boundaries where the closed loop's own recorder samples, so
it works the same with the Python and the compiled control callback. When the run ends,
:meth:`FrameRecorder.arrays` adds, for the same steps, what the loop recorded at full rate
(the stage-1 command u and Table 2's end-effector errors) and the references of the site tasks
at the frame times. With ``sim.video_fps = 0`` (the default) no recorder exists and the loop
pays one ``is None`` test per step.

``frames.npz`` (written by ``benchmarks.run`` into the job dir, compressed) holds:

- ``t`` (n,): the frame times (s, whole steps); ``qpos`` (n, nq): the state at those times;
- ``ctrl`` (n, nu): the actuator commands applied from that instant (the stage-1 command);
- ``ee_pos_err`` (n,) in m, ``ee_ori_err`` (n,): the end-effector errors of Table 2;
- ``ref_<task>_pos`` (n, 3) and ``ref_<task>_quat`` (4,): the position reference x_d(t) of each
  site task (``ee_pose``, ``base_pose``, ...) and, for a pose task, its desired orientation;
- ``ctrl_lo``, ``ctrl_hi`` (nu,): the actuator limits of the run (+-inf where unlimited);
- ``meta``: a JSON string (format version, fps, timestep, law, status, MJCF path and text,
  site and actuator names).

That is enough to replay the run exactly at the frame times: set ``qpos``, call
``mj_kinematics``; no re-simulation. :func:`load` reads it back and checks it.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from vmsctl.errors import VmsctlError

__all__ = ["FrameRecorder", "Recording", "RecordingError", "load", "to_npz_bytes",
           "FRAMES_FILE", "FORMAT_VERSION"]

FRAMES_FILE = "frames.npz"
FORMAT_VERSION = 1


class RecordingError(VmsctlError, ValueError):
    """A run dir without (usable) recorded frames."""


class FrameRecorder:
    """qpos at the steps k_j = round(j / (fps dt)); see the module docstring.

    The loop calls :meth:`capture` before ``mj_step`` when ``k == recorder.next_k``."""

    def __init__(self, exp, fps: float):
        self.exp, self.fps = exp, float(fps)
        self.dt = float(exp.model.opt.timestep)
        self.steps: list[int] = []
        self.qpos: list[np.ndarray] = []
        self.next_k = 0

    @classmethod
    def create(cls, exp) -> FrameRecorder | None:
        """A recorder for ``exp`` if ``sim.video_fps > 0``, else None."""
        fps = exp.cfg.sim.video_fps
        return cls(exp, fps) if fps > 0 else None

    def capture(self, k: int, qpos: np.ndarray) -> None:
        """Copy ``qpos`` (the state at the start of step ``k``) and set the next frame's step."""
        self.steps.append(k)
        self.qpos.append(qpos.copy())
        j = len(self.steps)
        self.next_k = max(k + 1, round(j / (self.fps * self.dt)))

    def arrays(self, k_done: int, ee_pos: np.ndarray, ee_ori: np.ndarray, u: np.ndarray,
               status: str) -> dict:
        """The recording as arrays (frames of the ``k_done`` completed steps only)."""
        exp = self.exp
        plant, m = exp.plant, exp.model
        n = sum(1 for k in self.steps if k < k_done)
        idx = np.asarray(self.steps[:n], dtype=int)
        t = idx * self.dt
        out = {
            "t": t,
            "qpos": np.asarray(self.qpos[:n], dtype=float).reshape(n, m.nq),
            "ctrl": u[idx].reshape(n, m.nu),
            "ee_pos_err": ee_pos[idx],
            "ee_ori_err": ee_ori[idx],
        }
        lo, hi = plant.ctrl_limits()
        out["ctrl_lo"], out["ctrl_hi"] = lo, hi
        sites = {}
        for task in exp.stack.tasks:
            pos_task = getattr(task, "pos", task)  # a SitePoseTask holds .pos and .ori
            ref = getattr(pos_task, "reference", None)
            site = getattr(pos_task, "site", None)
            if ref is None or site is None or getattr(task, "dim", 0) not in (3, 6):
                continue
            out[f"ref_{task.name}_pos"] = np.array([ref.value(ti) for ti in t]).reshape(n, 3)
            ori = getattr(task, "ori", None)
            if ori is not None:
                out[f"ref_{task.name}_quat"] = np.asarray(ori.quat_d, dtype=float)
            sites[task.name] = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, int(site))
        path = Path(plant.path)
        try:
            xml = mujoco.MjSpec.from_file(str(path)).to_xml()
        except Exception:  # the path is enough where the model cannot be written back
            xml = ""
        c = exp.cfg
        meta = {
            "format": FORMAT_VERSION,
            "fps": self.fps,
            "timestep": self.dt,
            "duration": float(c.scenario.duration),
            "controller": c.controller.name,
            "status": status,
            "mjcf": str(path.resolve()) if path.exists() else str(path),
            "model_xml": xml,
            "task_sites": sites,
            "ee_task": next((k for k in sites if k.startswith("ee_")), None),
            "thrusters": [int(a) for a in plant.thrusters],
            "motors": [int(a) for a in plant.motors],
            "actuator_names": [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
                               for a in range(m.nu)],
        }
        out["meta"] = np.array(json.dumps(meta))
        return out


def to_npz_bytes(arrays: dict) -> bytes:
    """A compressed ``.npz`` of ``arrays`` (for an atomic write)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


# ---------------------------------------------------------------------------- reading
@dataclass
class Recording:
    """A loaded ``frames.npz``: arrays by name (see the module docstring) and ``meta``."""

    path: Path
    arrays: dict
    meta: dict

    @property
    def t(self) -> np.ndarray:
        return self.arrays["t"]

    @property
    def n(self) -> int:
        return len(self.arrays["t"])

    def index_at(self, t: float) -> int:
        """The frame nearest to time ``t`` (frames sit on whole steps, so a frame time differs
        from j / fps by up to half a step); the first / last frame outside the recording."""
        tt = self.t
        i = int(np.searchsorted(tt, t))
        if i >= len(tt):
            return len(tt) - 1
        if i > 0 and t - tt[i - 1] <= tt[i] - t:
            return i - 1
        return i

    def load_spec(self) -> mujoco.MjSpec:
        """The run's model as an MjSpec: its MJCF text as recorded, else the file it names."""
        xml, path = self.meta.get("model_xml") or "", self.meta.get("mjcf") or ""
        if xml:
            try:
                spec = mujoco.MjSpec.from_string(xml)
                spec.compile()
                return spec
            except ValueError:  # MuJoCo's parse/compile error (e.g. assets beside the
                pass  # original file): the file it names is tried next, its error raised
        try:
            spec = mujoco.MjSpec.from_file(path)
            spec.compile()
            return spec
        except Exception as exc:
            raise RecordingError(f"{self.path}: cannot load the run's model (plant.mjcf="
                                 f"{path!r}): {str(exc).splitlines()[0]}") from None

    def load_model(self) -> mujoco.MjModel:
        return self.load_spec().compile()


def load(run_dir) -> Recording:
    """Read ``run_dir/frames.npz``; RecordingError (one line) if it is missing or unusable."""
    run_dir = Path(run_dir)
    f = run_dir / FRAMES_FILE if run_dir.is_dir() else run_dir
    if not f.is_file():
        raise RecordingError(f"{run_dir}: no recorded frames ({FRAMES_FILE} missing): run it "
                             f"with sim.video_fps=30 (e.g. python -m benchmarks.run "
                             f"sim.video_fps=30)")
    try:
        with np.load(f, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta")))
    except Exception as exc:
        raise RecordingError(f"{f}: not a readable frame recording "
                             f"({type(exc).__name__}: {exc})") from None
    missing = [k for k in ("t", "qpos", "ctrl") if k not in arrays]
    if missing or meta.get("format") != FORMAT_VERSION:
        raise RecordingError(f"{f}: not a frame recording of format {FORMAT_VERSION} "
                             f"(missing {missing or 'nothing'}, format {meta.get('format')})")
    if len(arrays["t"]) == 0:
        raise RecordingError(f"{f}: the recording holds no frames (status "
                             f"{meta.get('status')}, the run stopped before its first step)")
    return Recording(f, arrays, meta)

