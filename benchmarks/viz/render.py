"""Video of a recorded run: ``python -m benchmarks.render RUN_DIR|SWEEP_DIR [options]``.

Renders from ``frames.npz`` (a run with ``sim.video_fps > 0``, :mod:`vmsctl.sim.recording`); it
never re-simulates. ``RUN_DIR`` gives ``RUN_DIR/video.mp4``; a sweep dir (job dirs ``0/``,
``1/``, ... as ``benchmarks.run -m`` writes them) gives one synchronised grid of its jobs in
``SWEEP_DIR/video.mp4`` (the four laws of ``experiment=table2`` as 2 x 2), each panel labelled
with its law and equation (and the swept keys in which the jobs differ), all panels seen by
the same camera. In each panel: the end effector's reference as a green ghost (sphere and the
desired frame's axes) with its trail, the end effector's own trail (orange), each thruster's
force on the vehicle as an arrow (length |u| / limit x ``--arrow-length``, red at the limit),
and an overlay with time, law, Table 2's end-effector errors, the thrust 1-norm and the
number of saturated thrusters; a run that stopped early holds its last frame marked with its
status.

Options (all optional): ``--width/--height`` of one panel (even, default 640 x 480 for a run,
480 x 360 per panel for a sweep), ``--fps`` of the video (30), ``--speed`` simulated seconds
per video second (1), ``--start/--end`` (s of simulated time), ``--camera auto|ee|NAME`` (auto:
a fixed camera framing the whole run; ee: a close-up following the end effector's reference,
where centimetre errors show; NAME: a camera of the model), ``--azimuth/--elevation`` (deg),
``--distance`` (m), ``--format mp4|gif|webp`` (gif/webp: animated previews, all frames held in
memory: keep them small), ``--out FILE``, ``--only a,b`` (jobs of a sweep by dir or law name,
in that order), ``--cols``, ``--arrow-length``, ``--trail`` (s of trail, default all),
``--quality`` (mp4, 0-10), ``--no-overlay``.

Headless: ``MUJOCO_GL`` defaults to ``egl`` on Linux (Mesa's software EGL works without a
display or a GPU). Errors (no GL backend, a bad camera name or option, a dir without recorded
frames) are one line, ``vmsctl: error: ...``, and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vmsctl.errors import ConfigError, VmsctlError

__all__ = ["render", "main", "RenderError", "find_jobs", "DEFAULTS"]

FORMATS = ("mp4", "gif", "webp")
DEFAULTS = dict(fps=30.0, speed=1.0, azimuth=-120.0, elevation=-25.0, quality=6,
                arrow_length=0.8, run_size=(640, 480), grid_size=(480, 360))


class RenderError(VmsctlError, RuntimeError):
    """No OpenGL backend for headless rendering, or the video cannot be written."""


def _gl_default() -> None:
    """``MUJOCO_GL=egl`` on Linux unless set (read by MuJoCo when it is first imported)."""
    if sys.platform.startswith("linux"):
        os.environ.setdefault("MUJOCO_GL", "egl")


def _gl_hint(exc: BaseException) -> RenderError:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return RenderError(f"no OpenGL backend for headless rendering (MUJOCO_GL="
                       f"{os.environ.get('MUJOCO_GL', '')!r}: {type(exc).__name__}: {msg}); "
                       "install Mesa's EGL (Debian: apt-get install libegl1 libgl1-mesa-dri) "
                       "or set MUJOCO_GL to a backend that works here (egl, osmesa, glfw)")


def _mujoco():
    """Import MuJoCo and the scene helpers (the GL backend loads here)."""
    _gl_default()
    try:
        import mujoco

        from benchmarks.viz import playback
        from vmsctl.sim import recording
    except (ImportError, AttributeError, RuntimeError, OSError) as exc:
        raise _gl_hint(exc) from None
    return mujoco, playback, recording


# ---------------------------------------------------------------------------- jobs
@dataclass
class Job:
    """One panel: a run dir, its metrics and (if recorded) its frames."""

    dir: Path
    metrics: dict
    rec: object | None  # vmsctl.sim.recording.Recording
    why: str = ""  # why there are no frames
    label: str = ""
    model: object = None
    data: object = None
    ee_path: np.ndarray | None = None
    last_i: int = -1
    last_img: np.ndarray | None = None
    extra: list = field(default_factory=list)


def _metrics(d: Path) -> dict:
    try:
        return json.loads((d / "metrics.json").read_text())
    except (OSError, ValueError):
        return {}


def find_jobs(path: Path, only: list[str] | None = None) -> list[Job]:
    """The run at ``path``, or the job dirs of the sweep at ``path`` (numeric order)."""
    _, _, recording = _mujoco()
    path = Path(path)
    if not path.is_dir():
        raise ConfigError("RUN_DIR", str(path), "a run's output dir or a sweep dir")
    if (path / recording.FRAMES_FILE).is_file() or (path / "metrics.json").is_file():
        dirs = [path]
    else:
        dirs = sorted((d for d in path.iterdir() if d.is_dir() and (
            (d / "metrics.json").is_file() or (d / recording.FRAMES_FILE).is_file())),
            key=lambda d: (0, int(d.name)) if d.name.isdigit() else (1, d.name))
        if not dirs:
            raise recording.RecordingError(f"{path}: neither a run dir nor a sweep dir (no "
                                           "metrics.json or frames.npz in it or its subdirs)")
    jobs = []
    for d in dirs:
        m = _metrics(d)
        try:
            jobs.append(Job(d, m, recording.load(d)))
        except recording.RecordingError as exc:
            if len(dirs) == 1:
                raise
            jobs.append(Job(d, m, None, why=str(exc)))
    if only:
        picked = []
        for key in only:
            hit = [j for j in jobs if j.dir.name == key or j.metrics.get("controller") == key]
            if not hit:
                names = [f"{j.dir.name} ({j.metrics.get('controller')})" for j in jobs]
                raise ConfigError("--only", key, f"job dir or law names of {path}: "
                                  f"{', '.join(names)}")
            picked += [j for j in hit if j not in picked]
        jobs = picked
    if not any(j.rec is not None for j in jobs):
        raise recording.RecordingError(f"{path}: no job has recorded frames (frames.npz): run "
                                       "the sweep with sim.video_fps=30")
    _label(jobs)
    return jobs


def _label(jobs: list[Job]) -> None:
    """Law and equation, plus the overrides in which the jobs differ (the swept keys)."""
    from vmsctl.control.laws import LAWS

    ovs = [set(j.metrics.get("overrides") or []) for j in jobs]
    common = set.intersection(*ovs) if ovs else set()
    for j, o in zip(jobs, ovs, strict=True):
        law = j.metrics.get("controller") or (j.rec.meta.get("controller") if j.rec else "?")
        eq = getattr(LAWS.get(law), "equation", "") or ""
        j.label = f"{law} {eq}".strip()
        j.extra = sorted(x for x in o - common if not x.startswith(("controller=", "experiment=")))


# ---------------------------------------------------------------------------- overlay
def _font(size: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: the fixed bitmap font
        return ImageFont.load_default()


def _overlay(img: np.ndarray, job: Job, t: float, i: int, speed: float) -> np.ndarray:
    """Text on a panel: label, time, errors, thrust; a status badge after an early stop."""
    from PIL import Image, ImageDraw

    h, w = img.shape[:2]
    fs = max(9, h // 24)
    font, small = _font(fs), _font(max(8, int(fs * 0.75)))
    im = Image.fromarray(img)
    dr = ImageDraw.Draw(im, "RGBA")
    rec = job.rec
    lines = [f"{job.label}   t = {t:6.2f} s" + (f"  (x{speed:g})" if speed != 1 else "")]
    if job.extra:
        lines.append(", ".join(job.extra))
    if rec is not None:
        a = rec.arrays
        ep, eo = float(a["ee_pos_err"][i]), float(a["ee_ori_err"][i])
        lines.append(f"ee error {100 * ep:6.2f} cm   ori {eo:.2e}")
        thr = rec.meta.get("thrusters", [])
        u = a["ctrl"][i]
        lo, hi = a["ctrl_lo"], a["ctrl_hi"]
        nsat = sum(1 for k in thr if u[k] >= hi[k] - 1e-9 or u[k] <= lo[k] + 1e-9)
        lines.append(f"thrust |u|1 {np.abs(u[thr]).sum():6.1f} N   saturated {nsat}/{len(thr)}")
    y = 4
    box_w = max(dr.textlength(s, font=font) for s in lines) + 10
    dr.rectangle([0, 0, box_w, 6 + len(lines) * (fs + 3)], fill=(0, 0, 0, 110))
    for s in lines:
        dr.text((5, y), s, font=font, fill=(255, 255, 255, 255))
        y += fs + 3
    status = (rec.meta.get("status") if rec is not None else job.metrics.get("status")) or "?"
    ended = rec is None or t > rec.t[-1] + 1.5 / rec.meta["fps"]
    if ended and status != "ok":
        msg = job.metrics.get("message") or job.why or ""
        badge = f"{status.upper()}" + (f" at t = {rec.t[-1]:.2f} s" if rec is not None else "")
        dr.rectangle([0, h - 2 * fs - 10, w, h], fill=(150, 0, 0, 170))
        dr.text((5, h - 2 * fs - 7), badge, font=font, fill=(255, 255, 255, 255))
        dr.text((5, h - fs - 4), msg[:int(w / (0.5 * fs))], font=small, fill=(255, 255, 255))
    elif h >= 240:
        legend = "green: reference (ghost, trail)   orange: end effector   arrows: thrust/limit"
        dr.text((5, h - fs - 2), legend, font=small, fill=(255, 255, 255, 200))
    return np.asarray(im)


# ---------------------------------------------------------------------------- writing
class _Writer:
    """mp4 through imageio-ffmpeg (libx264, yuv420p); gif/webp through Pillow at the end."""

    def __init__(self, path: Path, fmt: str, fps: float, quality: int):
        self.path, self.fmt, self.fps, self.frames = path, fmt, fps, []
        self.tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
        self.w = None
        if fmt == "mp4":
            import imageio.v2 as iio

            self.w = iio.get_writer(self.tmp, format="FFMPEG", fps=fps, codec="libx264",
                                    quality=quality, macro_block_size=1, pixelformat="yuv420p",
                                    ffmpeg_log_level="error")

    def append(self, img: np.ndarray) -> None:
        if self.w is not None:
            self.w.append_data(img)
        else:
            from PIL import Image

            self.frames.append(Image.fromarray(img))

    def close(self) -> None:
        if self.w is not None:
            self.w.close()
        else:
            opts = dict(save_all=True, append_images=self.frames[1:],
                        duration=max(1, round(1000 / self.fps)), loop=0)
            if self.fmt == "webp":
                opts.update(quality=70, method=4)
            else:
                opts.update(optimize=True)
            self.frames[0].save(self.tmp, format=self.fmt.upper(), **opts)
        os.replace(self.tmp, self.path)

    def abort(self) -> None:
        try:
            if self.w is not None:
                self.w.close()
        finally:
            self.tmp.unlink(missing_ok=True)


# ---------------------------------------------------------------------------- render
def _check(a: argparse.Namespace) -> None:
    for key in ("width", "height"):
        v = getattr(a, key)
        if v is not None and (v < 16 or v % 2):
            raise ConfigError(f"--{key}", v, "an even number of pixels >= 16")
    for key in ("fps", "speed", "arrow_length"):
        v = getattr(a, key)
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"--{key.replace('_', '-')}", v, "a finite number > 0")
    if not 0 <= a.quality <= 10:
        raise ConfigError("--quality", a.quality, "0 to 10 (imageio-ffmpeg's scale)")
    if a.cols is not None and a.cols < 1:
        raise ConfigError("--cols", a.cols, "a whole number >= 1")
    if a.distance is not None and not (math.isfinite(a.distance) and a.distance > 0):
        raise ConfigError("--distance", a.distance, "metres > 0")
    if a.trail is not None and not a.trail >= 0:
        raise ConfigError("--trail", a.trail, "seconds >= 0")


def render(path, *, out=None, fmt=None, width=None, height=None, fps=DEFAULTS["fps"],
           speed=DEFAULTS["speed"], start=0.0, end=None, camera="auto",
           azimuth=DEFAULTS["azimuth"], elevation=DEFAULTS["elevation"], distance=None,
           only=None, cols=None,
           arrow_length=DEFAULTS["arrow_length"], trail=None, quality=DEFAULTS["quality"],
           overlay=True, quiet=False) -> dict:
    """Render ``path`` (a run or sweep dir) to a video; returns what was written (path, frames,
    size, seconds, simulated seconds). Raises VmsctlError subclasses on bad input."""
    t0 = time.perf_counter()
    mujoco, pb, _ = _mujoco()
    path = Path(path)
    if fmt is None:
        suf = Path(out).suffix.lstrip(".").lower() if out else "mp4"
        fmt = suf if suf in FORMATS else "mp4"
    if fmt not in FORMATS:
        raise ConfigError("--format", fmt, f"one of {', '.join(FORMATS)}")
    _check(argparse.Namespace(width=width, height=height, fps=fps, speed=speed,
                              arrow_length=arrow_length, quality=quality, cols=cols, trail=trail,
                              distance=distance))
    jobs = find_jobs(path, only)
    grid = len(jobs) > 1
    w0, h0 = DEFAULTS["grid_size"] if len(jobs) > 1 else DEFAULTS["run_size"]
    width, height = width or w0, height or h0
    out = Path(out) if out else path / f"video.{fmt}"
    ncol = cols or (math.ceil(math.sqrt(len(jobs))) if grid else 1)
    nrow = math.ceil(len(jobs) / ncol)
    style = pb.Style(arrow_length=arrow_length,
                     trail_seconds=math.inf if trail is None else float(trail))
    models: dict[str, object] = {}
    renderers: dict[int, object] = {}
    live = [j for j in jobs if j.rec is not None]
    for j in live:
        key = j.rec.meta.get("model_xml") or j.rec.meta.get("mjcf")
        if key not in models:
            models[key] = pb.render_model(j.rec, width, height)
        j.model = models[key]
        if j.model.nq != j.rec.arrays["qpos"].shape[1]:
            raise ConfigError("RUN_DIR", str(j.dir), f"a recording whose qpos matches its model "
                              f"(nq {j.model.nq} != {j.rec.arrays['qpos'].shape[1]})")
        j.data = mujoco.MjData(j.model)
        j.ee_path = pb.ee_positions(j.model, j.rec)
    if camera == "auto":
        cam = pb.auto_camera([j.model for j in live], [j.rec for j in live], width / height,
                             azimuth, elevation)
        if distance is not None:
            cam.distance = distance
    elif camera == "ee":
        for j in live:
            pb.follow_camera(j.rec, 0, azimuth, elevation, 1.0)  # checks for the task
        cam = None
    else:
        cam = pb.named_camera(live[0].model, camera)
    try:
        for j in live:
            if id(j.model) not in renderers:
                renderers[id(j.model)] = mujoco.Renderer(j.model, height, width)
    except Exception as exc:
        raise _gl_hint(exc) from None
    t_end = max(min(float(j.rec.meta.get("duration", j.rec.t[-1])),
                    float(j.rec.t[-1]) + 1.0 / float(j.rec.meta["fps"])) for j in live)
    if end is not None:
        t_end = min(t_end, float(end))
    n_out = int(math.floor((t_end - start) * fps / speed + 1e-9))
    if n_out < 1:
        raise ConfigError("--start", start, f"a window with at least one frame before "
                          f"t = {t_end:g} s (the end of the recording or --end)")
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = _Writer(out, fmt, fps, quality)
    blank = np.full((height, width, 3), 40, dtype=np.uint8)
    try:
        for n in range(n_out):
            t = start + n * speed / fps
            tiles = []
            for j in jobs:
                if j.rec is None:
                    img = _overlay(blank.copy(), j, t, 0, speed) if overlay else blank
                else:
                    i = j.rec.index_at(t)
                    if i != j.last_i:
                        r = renderers[id(j.model)]
                        pb.set_frame(j.model, j.data, j.rec, i)
                        c = cam or pb.follow_camera(j.rec, i, azimuth, elevation,
                                                    distance or 1.5)
                        r.update_scene(j.data, camera=c)
                        pb.decorate(r.scene, j.model, j.data, j.rec, i, style, j.ee_path)
                        j.last_img, j.last_i = r.render(), i
                    img = _overlay(j.last_img, j, t, i, speed) if overlay else j.last_img
                tiles.append(img)
            tiles += [blank] * (ncol * nrow - len(tiles))
            rows = [np.concatenate(tiles[r * ncol:(r + 1) * ncol], axis=1) for r in range(nrow)]
            writer.append(np.ascontiguousarray(np.concatenate(rows, axis=0)))
        writer.close()
    except BaseException:
        writer.abort()
        raise
    finally:
        for r in renderers.values():
            r.close()
    wall = time.perf_counter() - t0
    sim_s = n_out * speed / fps
    info = dict(path=str(out), frames=n_out, width=ncol * width, height=nrow * height,
                bytes=out.stat().st_size, seconds=wall, sim_seconds=sim_s, panels=len(jobs))
    if not quiet:
        print(f"wrote {out} ({n_out} frames, {ncol * width}x{nrow * height}, {len(jobs)} "
              f"panel{'s' if len(jobs) > 1 else ''}, {info['bytes'] / 1e6:.2f} MB) in "
              f"{wall:.1f} s ({wall / sim_s:.2f} s per simulated second)", flush=True)
    return info


# ---------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m benchmarks.render",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a run's output dir or a sweep dir, recorded with sim.video_fps")
    p.add_argument("--out", help="output file (default DIR/video.FORMAT)")
    p.add_argument("--format", dest="fmt", choices=FORMATS, help="mp4 (default), gif, webp")
    p.add_argument("--width", type=int, help="panel width, even (640 run, 480 sweep panel)")
    p.add_argument("--height", type=int, help="panel height, even (480 run, 360 sweep panel)")
    p.add_argument("--fps", type=float, default=DEFAULTS["fps"], help="video frames per second")
    p.add_argument("--speed", type=float, default=DEFAULTS["speed"],
                   help="simulated seconds per video second")
    p.add_argument("--start", type=float, default=0.0, help="first simulated second")
    p.add_argument("--end", type=float, help="last simulated second (default: the end)")
    p.add_argument("--camera", default="auto",
                   help="auto (fixed, frames the run), ee (follows the end effector's "
                   "reference) or a camera name of the model")
    p.add_argument("--distance", type=float,
                   help="camera distance (m) for auto (default: fitted) and ee (1.5)")
    p.add_argument("--azimuth", type=float, default=DEFAULTS["azimuth"], help="deg (auto)")
    p.add_argument("--elevation", type=float, default=DEFAULTS["elevation"], help="deg (auto)")
    p.add_argument("--only", help="comma-separated job dirs or law names of a sweep, in order")
    p.add_argument("--cols", type=int, help="panels per row (default ceil(sqrt(jobs)))")
    p.add_argument("--arrow-length", type=float, default=DEFAULTS["arrow_length"],
                   help="thruster arrow length at the actuator limit (m)")
    p.add_argument("--trail", type=float, help="seconds of trail behind the frame (default all)")
    p.add_argument("--quality", type=int, default=DEFAULTS["quality"], help="mp4 quality 0-10")
    p.add_argument("--no-overlay", action="store_true", help="no text on the frames")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary line")
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    from benchmarks.run import error_message

    try:
        render(a.dir, out=a.out, fmt=a.fmt, width=a.width, height=a.height, fps=a.fps,
               speed=a.speed, start=a.start, end=a.end, camera=a.camera, azimuth=a.azimuth,
               elevation=a.elevation, distance=a.distance,
               only=a.only.split(",") if a.only else None, cols=a.cols,
               arrow_length=a.arrow_length, trail=a.trail, quality=a.quality,
               overlay=not a.no_overlay, quiet=a.quiet)
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr, flush=True)
        return 2
    from benchmarks.sweep.report import write_report_quietly

    write_report_quietly(a.dir, "the render", quiet=a.quiet)  # the video beside the sweep's report
    return 0


if __name__ == "__main__":
    sys.exit(main())
