"""Frame recording (sim.video_fps), benchmarks.viz.render and benchmarks.viz.replay.

The recording is checked in-process (frame times, the state it holds, no effect on the run, the
Python and the compiled callback paths agree). Rendering runs headless in subprocesses (MuJoCo
picks its GL backend at import): a 1 s clip at low resolution (frame count, size, frames that
differ), a sweep grid, an animated preview, and the one-line errors with exit code 2. The
rendering tests skip, saying why, where no headless GL backend (EGL) exists.
"""

from __future__ import annotations

import ctypes.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks.viz.replay import KEY_LEFT, KEY_RIGHT, KEY_SPACE, KEY_UP, Player
from vmsctl.config import ExperimentConf
from vmsctl.sim import recording
from vmsctl.sim.experiment import Experiment

ROOT = Path(__file__).resolve().parent.parent
FPS = 10


def _py(args, env=None, timeout=240):
    e = dict(os.environ)
    e.update(env or {})
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=e, capture_output=True,
                          text=True, timeout=timeout)


def _conf(duration=0.3, fps=20.0, **sim) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.scenario.duration, c.scenario.transient = duration, duration / 2
    c.sim.video_fps = fps
    for k, v in sim.items():
        setattr(c.sim, k, v)
    return c


# ---------------------------------------------------------------------------- recording
def test_frames_at_the_frame_rate_hold_the_run_state():
    exp = Experiment(_conf())
    q0 = exp.data.qpos.copy()
    r = exp.run()
    f = r.frames
    n = len(f["t"])
    assert n == 6  # 0.3 s at 20 frames/s
    np.testing.assert_allclose(f["t"], np.arange(n) / 20.0, atol=5e-4)
    np.testing.assert_array_equal(f["qpos"][0], q0)
    assert np.all(np.abs(np.diff(f["qpos"], axis=0)).max(axis=1) > 0)  # the vehicle moves
    # the stage-1 command of each frame's step is the one in the time series (every 10 steps)
    ts = r.timeseries
    for j, t in enumerate(f["t"]):  # frames at steps 0, 50, 100, ...: rows every 10 steps
        row = ts[np.isclose(ts["t"], t, atol=1e-9)]
        assert len(row) == 1
        assert f["ctrl"][j][0] == row["u_thr_surge_port"].iloc[0]
    assert f["ref_ee_pose_pos"].shape == (n, 3) and f["ref_ee_pose_quat"].shape == (4,)
    ref = f["ref_ee_pose_pos"]  # x_d(t) = p0 + 0.2 sin(2 pi t / 10) e_x (docs/implementation.md)
    np.testing.assert_allclose(ref - ref[0], np.outer(0.2 * np.sin(2 * np.pi * f["t"] / 10),
                                                      [1, 0, 0]), atol=1e-12)
    assert f["ee_pos_err"][0] == pytest.approx(np.sqrt(3) * 0.1, rel=1e-6)  # 10 cm per axis


def test_recording_does_not_change_the_run_and_is_off_by_default():
    assert ExperimentConf().sim.video_fps == 0
    off = Experiment(_conf(fps=0.0)).run()
    on = Experiment(_conf(fps=30.0)).run()
    assert off.frames is None and on.frames is not None
    for k in ("pos_mean_cm", "ori_mean", "energy_thrusters", "energy_joints"):
        assert on.metrics[k] == off.metrics[k]


def test_python_and_compiled_callbacks_record_the_same_frames():
    comp = Experiment(_conf(duration=0.1, fps=50.0)).run()
    py = Experiment(_conf(duration=0.1, fps=50.0, compiled=False)).run()
    assert comp.metrics["callback"] == "compiled" and py.metrics["callback"] == "python"
    np.testing.assert_array_equal(comp.frames["t"], py.frames["t"])
    np.testing.assert_allclose(comp.frames["qpos"], py.frames["qpos"], atol=1e-9)
    np.testing.assert_allclose(comp.frames["ctrl"], py.frames["ctrl"], atol=1e-6)


def test_video_fps_is_validated():
    from vmsctl.errors import ConfigError

    for bad in (-1.0, float("nan"), 2000.0):
        with pytest.raises(ConfigError, match="sim.video_fps"):
            Experiment(_conf(fps=bad))


# ---------------------------------------------------------------------------- a recorded run
@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("video") / "run"
    r = _py(["-m", "benchmarks.run", "scenario.duration=1", "scenario.transient=0.5",
             f"sim.video_fps={FPS}", "quiet=true", f"hydra.run.dir={d}"])
    assert r.returncode == 0, r.stderr[-2000:]
    return d


@pytest.fixture(scope="module")
def gl() -> None:
    probe = ("import os; os.environ.setdefault('MUJOCO_GL', 'egl'); import mujoco; "
             "m = mujoco.MjModel.from_xml_string('<mujoco/>'); mujoco.Renderer(m, 16, 16).render()")
    r = _py(["-c", probe], timeout=120)
    if r.returncode:
        last = (r.stderr.strip().splitlines() or ["?"])[-1]
        pytest.skip(f"no headless OpenGL backend (MUJOCO_GL={os.environ.get('MUJOCO_GL', 'egl')}"
                    f"): {last}")


def _one_error_line(r) -> str:
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vmsctl: error: "), r.stderr
    return lines[0]


def _read_video(path: Path) -> np.ndarray:
    """The frames of a video, read in a child process: imageio-ffmpeg leaves ffmpeg's pipes to
    the garbage collector, whose ResourceWarning (an error here: pyproject's filterwarnings)
    would fall on whichever test collects them."""
    out = path.with_suffix(".frames.npy")
    code = ("import sys, numpy as np, imageio.v2 as iio\n"
            "with iio.get_reader(sys.argv[1]) as rd:\n"
            "    np.save(sys.argv[2], np.array([f for f in rd]))\n")
    r = subprocess.run([sys.executable, "-c", code, str(path), str(out)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return np.load(out)


def test_run_dir_holds_its_frames(run_dir):
    rec = recording.load(run_dir)
    assert rec.n == FPS and rec.meta["fps"] == FPS and rec.meta["controller"] == "csma"
    assert rec.load_model().nq == rec.arrays["qpos"].shape[1]
    assert json.loads((run_dir / "metrics.json").read_text())["status"] == "ok"


def test_render_a_one_second_clip(run_dir, gl, tmp_path):
    out = tmp_path / "clip.mp4"
    r = _py(["-m", "benchmarks.render", str(run_dir), "--out", str(out), "--width", "96",
             "--height", "64", "--fps", str(FPS), "--no-overlay"])
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "per simulated second" in r.stdout
    v = _read_video(out)
    assert v.shape == (FPS, 64, 96, 3)
    diffs = np.abs(np.diff(v.astype(float), axis=0)).mean(axis=(1, 2, 3))
    assert np.all(diffs > 0.05), diffs  # every frame differs from the one before
    assert np.abs(v[-1].astype(float) - v[0]).mean() > 1.0  # the vehicle has moved
    assert v.std() > 5  # not a blank image


def test_render_a_sweep_as_a_labelled_grid(run_dir, gl, tmp_path):
    sweep = tmp_path / "sweep"
    shutil.copytree(run_dir, sweep / "0")
    shutil.copytree(run_dir, sweep / "1")
    m = json.loads((sweep / "1" / "metrics.json").read_text())
    m["controller"] = "standard"
    (sweep / "1" / "metrics.json").write_text(json.dumps(m))
    (sweep / "2").mkdir()  # a failed job: no frames, a grey panel with its status
    (sweep / "2" / "metrics.json").write_text(json.dumps({"controller": "smc",
                                                          "status": "failed",
                                                          "message": "boom"}))
    r = _py(["-m", "benchmarks.render", str(sweep), "--width", "80", "--height", "60",
             "--fps", "10", "--end", "0.3"])
    assert r.returncode == 0, r.stderr
    v = _read_video(sweep / "video.mp4")
    assert v.shape == (3, 120, 160, 3)  # 3 jobs: 2 x 2 panels of 80 x 60
    assert np.abs(v[:, :60, :80].astype(float) - v[:, :60, 80:]).mean() > 0.5  # own labels
    page = (sweep / "report.html").read_text()  # benchmarks.sweep.report: the video beside the jobs
    assert '<video controls preload="metadata" src="video.mp4">' in page and 'href="1/"' in page
    r = _py(["-m", "benchmarks.render", str(sweep), "--only", "standard,0", "--format", "gif",
             "--width", "80", "--height", "60", "--fps", "10", "--end", "0.3"])
    assert r.returncode == 0, r.stderr
    from PIL import Image

    with Image.open(sweep / "video.gif") as im:
        assert im.size == (160, 60) and im.n_frames == 3


def _main_error_line(main, argv, capsys) -> str:
    """``main(argv)`` in-process (these errors come before any GL context): exit 2, one line."""
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vmsctl: error: "), err
    return err[0]


def test_render_errors_are_one_line_and_exit_2(run_dir, tmp_path, capsys):
    from benchmarks.viz.render import main

    empty = tmp_path / "norun"
    empty.mkdir()
    (empty / "metrics.json").write_text("{}")
    assert "sim.video_fps" in _main_error_line(main, [str(empty)], capsys)
    line = _main_error_line(main, [str(run_dir), "--camera", "nope"], capsys)
    assert "--camera" in line and "nope" in line
    assert "--width" in _main_error_line(main, [str(run_dir), "--width", "97"], capsys)
    assert "--only" in _main_error_line(main, [str(run_dir), "--only", "smc"], capsys)
    assert not (run_dir / "video.mp4").exists()


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is not None,
                    reason="OSMesa is installed here, so MUJOCO_GL=osmesa is a working backend")
def test_render_without_a_gl_backend_is_one_line(run_dir):
    r = _py(["-m", "benchmarks.render", str(run_dir)],
            env={"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"})
    assert "no OpenGL backend" in _one_error_line(r)


# ---------------------------------------------------------------------------- replay
def test_replay_without_a_display_is_one_line(run_dir, tmp_path, capsys, monkeypatch):
    from benchmarks.viz.replay import main

    if not sys.platform.startswith("linux"):
        pytest.skip("the display check is Linux's (DISPLAY / WAYLAND_DISPLAY)")
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL"):
        monkeypatch.delenv(k, raising=False)
    assert "display" in _main_error_line(main, [str(run_dir)], capsys)
    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert "MUJOCO_GL" in _main_error_line(main, [str(run_dir)], capsys)
    (tmp_path / "metrics.json").write_text("{}")
    assert "sim.video_fps" in _main_error_line(main, [str(tmp_path)], capsys)


def test_replay_keys_play_pause_and_scrub():
    p = Player(n=50, fps=10.0)
    p.advance(0.25)
    assert p.i == 2 and p.playing
    p.key(KEY_SPACE)
    p.advance(1.0)
    assert p.i == 2 and not p.playing
    p.key(KEY_RIGHT)
    p.key(KEY_UP)
    assert p.i == 13
    for _ in range(20):
        p.key(KEY_LEFT)
    assert p.i == 0
    p.key(KEY_SPACE)
    p.advance(5.0)
    assert p.i == 0  # looped: 50 frames at 10 frames/s
