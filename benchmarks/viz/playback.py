"""A recorded run's scene at one frame, shared by ``benchmarks.viz.render`` and
``benchmarks.viz.replay``.

- :func:`render_model`: the run's model with a water-coloured sky and two shadowless lights
  added where the model brings no lights of its own (shadows and the big skybox of
  ``mjcf/aiauv/scene.xml`` cost about 10x the render time under Mesa's software EGL);
- :func:`auto_camera`: one fixed free camera that frames every body and the reference over the
  whole run (or several runs, for a synchronised grid): the bounding sphere of the geoms'
  bounding spheres and the reference points, fitted into the narrower field of view;
- :func:`decorate`: geoms added to a scene (``Renderer.scene`` or the viewer's ``user_scn``):
  the end effector's reference as a translucent ghost (sphere and the desired frame's axes), the
  trail of the reference (green) and of the end effector (orange) up to the frame, and each
  thruster's force on the vehicle as an arrow along its force direction, length |u| / limit
  times ``arrow_length``, starting ``arrow_offset`` from the thruster (outside the hull; red
  at the limit).

Nothing here re-simulates: the state is the recorded ``qpos``, put through ``mj_kinematics``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from vmsctl.errors import ConfigError
from vmsctl.sim.recording import Recording

__all__ = ["render_model", "set_frame", "auto_camera", "follow_camera", "named_camera",
           "decorate", "ee_positions", "Style"]

GHOST_RGBA = np.array([0.2, 1.0, 0.35, 0.45], dtype=np.float32)
REF_TRAIL_RGBA = np.array([0.2, 1.0, 0.35, 0.9], dtype=np.float32)
EE_TRAIL_RGBA = np.array([1.0, 0.55, 0.1, 0.9], dtype=np.float32)
AXIS_RGBA = (np.array([1, 0.2, 0.2, 0.6], dtype=np.float32),
             np.array([0.2, 1, 0.2, 0.6], dtype=np.float32),
             np.array([0.3, 0.4, 1, 0.6], dtype=np.float32))


@dataclass
class Style:
    """Sizes of the added geoms (m) and how much trail to draw."""

    ghost_radius: float = 0.13  # a little wider than the hull, seen around the tip
    axis_length: float = 0.15
    trail_width: float = 3.0  # pixels (GL lines: far cheaper than capsules in software GL)
    trail_seconds: float = math.inf  # reference / end-effector trail behind the frame
    trail_segments: int = 120  # at most this many segments per trail
    arrow_length: float = 0.8  # m at the actuator limit
    arrow_width: float = 0.035
    arrow_offset: float = 0.12  # m: arrows start here along their direction (outside the hull)


# ---------------------------------------------------------------------------- the model
def render_model(rec: Recording, width: int, height: int) -> mujoco.MjModel:
    """The run's model for rendering at ``width`` x ``height`` (offscreen buffer large enough);
    lights and a sky are added where the model has no lights."""
    spec = rec.load_spec()
    g = spec.visual.global_
    g.offwidth, g.offheight = max(int(g.offwidth), width), max(int(g.offheight), height)
    if not spec.lights:
        spec.add_texture(name="vmsctl_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                         builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                         rgb1=[0.1, 0.4, 0.55], rgb2=[0.0, 0.05, 0.1], width=128, height=768)
        for name, pos, direction, diffuse in (("vmsctl_sun", [0, 0, 10], [0, 0, -1], 0.7),
                                              ("vmsctl_fill", [2, -3, 3], [-0.3, 0.6, -0.7], 0.3)):
            light = spec.worldbody.add_light(name=name, pos=pos, dir=direction,
                                             diffuse=[diffuse] * 3, castshadow=False)
            light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
        spec.visual.headlight.diffuse = [0.6] * 3
        spec.visual.headlight.ambient = [0.3] * 3
        spec.visual.headlight.specular = [0.0] * 3
        spec.visual.rgba.haze = [0.05, 0.25, 0.35, 1.0]
    return spec.compile()


def set_frame(model: mujoco.MjModel, data: mujoco.MjData, rec: Recording, i: int) -> None:
    """``data`` at recorded frame ``i``: qpos, ctrl and time; positions by ``mj_kinematics``."""
    data.qpos[:] = rec.arrays["qpos"][i]
    data.ctrl[:] = rec.arrays["ctrl"][i]
    data.time = float(rec.t[i])
    mujoco.mj_kinematics(model, data)


# ---------------------------------------------------------------------------- cameras
def _run_points(model: mujoco.MjModel, rec: Recording, samples: int = 60):
    """Centres and radii of every visible geom over ``samples`` frames, with the references."""
    data = mujoco.MjData(model)
    vis = np.flatnonzero(model.geom_group < 3)  # groups 0-2: what MuJoCo shows by default
    pts, rad = [], []
    for i in np.unique(np.linspace(0, rec.n - 1, min(samples, rec.n)).astype(int)):
        set_frame(model, data, rec, int(i))
        pts.append(data.geom_xpos[vis].copy())
        rad.append(model.geom_rbound[vis])
    for key, arr in rec.arrays.items():
        if key.startswith("ref_") and key.endswith("_pos"):
            pts.append(arr)
            rad.append(np.zeros(len(arr)))
    return np.concatenate(pts), np.concatenate(rad)


def auto_camera(models: list[mujoco.MjModel], recs: list[Recording], aspect: float,
                azimuth: float, elevation: float, margin: float = 1.05) -> mujoco.MjvCamera:
    """A fixed free camera at ``azimuth`` / ``elevation`` (deg) framing all ``recs`` at once:
    looking at the centre of the points' bounding box, at the least distance that keeps every
    geom's bounding sphere (and the references) inside both fields of view."""
    P, R = zip(*(_run_points(m, r) for m, r in zip(models, recs, strict=True)), strict=True)
    pts, rad = np.concatenate(P), np.concatenate(R)
    centre = 0.5 * ((pts - rad[:, None]).min(axis=0) + (pts + rad[:, None]).max(axis=0))
    az, el = math.radians(azimuth), math.radians(elevation)
    fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
    right = np.cross(fwd, up)
    ty = math.tan(math.radians(float(models[0].vis.global_.fovy)) / 2)
    tx = ty * aspect
    d = pts - centre  # centre the view on the projected extent, not the world box
    xs, ys = d @ right, d @ up
    centre = centre + right * 0.5 * ((xs - rad).min() + (xs + rad).max()) \
        + up * 0.5 * ((ys - rad).min() + (ys + rad).max())
    d = pts - centre
    depth, x, y = d @ fwd, np.abs(d @ right) + rad, np.abs(d @ up) + rad
    dist = float(np.max(np.maximum(x / tx, y / ty) - depth + rad))
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = margin * max(dist, 1e-3)
    cam.azimuth, cam.elevation = azimuth, elevation
    return cam


def follow_camera(rec: Recording, i: int, azimuth: float, elevation: float,
                  distance: float) -> mujoco.MjvCamera:
    """A free camera looking at the end effector's reference at frame ``i`` (a close-up that
    shows centimetre errors; ``--camera ee``)."""
    task = rec.meta.get("ee_task")
    ref = rec.arrays.get(f"ref_{task}_pos") if task else None
    if ref is None:
        raise ConfigError("--camera", "ee", "'auto' or a model camera: this run has no "
                          "end-effector task to follow")
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = ref[i]
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


def named_camera(model: mujoco.MjModel, name: str) -> mujoco.MjvCamera:
    """The model's camera ``name``; ConfigError naming the accepted values if there is none."""
    cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cid < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, c) for c in range(model.ncam)]
        raise ConfigError("--camera", name, "'auto' (a fixed camera framing the whole run), "
                          "'ee' (following the end effector's reference) or a "
                          f"camera of the model ({', '.join(names) if names else 'it has none'})")
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
    cam.fixedcamid = cid
    return cam


# ---------------------------------------------------------------------------- decorations
def _add(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return g


def _sphere(scene, pos, radius, rgba) -> None:
    g = _add(scene)
    if g is not None:
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([radius, 0, 0]),
                            np.asarray(pos, dtype=float), np.eye(3).ravel(), rgba)


def _connector(scene, kind, width, a, b, rgba) -> None:
    g = _add(scene)
    if g is not None:
        mujoco.mjv_initGeom(g, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(g, kind, width, np.asarray(a, dtype=float), np.asarray(b, dtype=float))


def _trail(scene, pts: np.ndarray, width: float, rgba, segments: int) -> None:
    if len(pts) < 2:
        return
    idx = np.unique(np.linspace(0, len(pts) - 1, min(segments + 1, len(pts))).astype(int))
    for a, b in zip(idx[:-1], idx[1:], strict=True):
        if np.linalg.norm(pts[b] - pts[a]) > 1e-6:
            _connector(scene, mujoco.mjtGeom.mjGEOM_LINE, width, pts[a], pts[b], rgba)


def ee_positions(model: mujoco.MjModel, rec: Recording) -> np.ndarray:
    """The end-effector site's world position at every frame (n x 3), from qpos."""
    site = _ee_site(model, rec)
    if site is None:
        return np.zeros((0, 3))
    data = mujoco.MjData(model)
    out = np.empty((rec.n, 3))
    for i in range(rec.n):
        data.qpos[:] = rec.arrays["qpos"][i]
        mujoco.mj_kinematics(model, data)
        out[i] = data.site_xpos[site]
    return out


def _ee_site(model, rec: Recording) -> int | None:
    task = rec.meta.get("ee_task")
    name = (rec.meta.get("task_sites") or {}).get(task) if task else None
    if not name:
        return None
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    return sid if sid >= 0 else None


def decorate(scene: mujoco.MjvScene, model: mujoco.MjModel, data: mujoco.MjData,
             rec: Recording, i: int, style: Style, ee_path: np.ndarray | None = None) -> None:
    """Add the ghost reference, the trails and the thruster arrows of frame ``i`` to ``scene``
    (``data`` set by :func:`set_frame`; ``ee_path`` from :func:`ee_positions`, for the trail)."""
    task = rec.meta.get("ee_task")
    ref = rec.arrays.get(f"ref_{task}_pos") if task else None
    t = rec.t
    first = int(np.searchsorted(t, t[i] - style.trail_seconds)) if math.isfinite(
        style.trail_seconds) else 0
    if ref is not None:
        p = ref[i]
        _sphere(scene, p, style.ghost_radius, GHOST_RGBA)
        quat = rec.arrays.get(f"ref_{task}_quat")
        if quat is not None:
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, quat)
            R = R.reshape(3, 3)
            for k in range(3):
                _connector(scene, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.006, p,
                           p + style.axis_length * R[:, k], AXIS_RGBA[k])
        _trail(scene, ref[first:i + 1], style.trail_width, REF_TRAIL_RGBA, style.trail_segments)
    if ee_path is not None and len(ee_path):
        _trail(scene, ee_path[first:i + 1], style.trail_width, EE_TRAIL_RGBA, style.trail_segments)
    _thruster_arrows(scene, model, data, rec, i, style)


def _thruster_arrows(scene, model, data, rec: Recording, i: int, style: Style) -> None:
    u = rec.arrays["ctrl"][i]
    hi, lo = rec.arrays["ctrl_hi"], rec.arrays["ctrl_lo"]
    umax = np.abs(rec.arrays["ctrl"]).max(axis=0)  # the scale of an unlimited actuator
    for a in rec.meta.get("thrusters", []):
        lim = max(abs(lo[a]), abs(hi[a]))
        lim = lim if math.isfinite(lim) and lim > 0 else max(float(umax[a]), 1e-9)
        frac = min(abs(float(u[a])) / lim, 1.0)
        if frac < 0.03 or model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_SITE:
            continue
        sid = int(model.actuator_trnid[a, 0])
        R = data.site_xmat[sid].reshape(3, 3)
        direction = R @ model.actuator_gear[a, :3]
        n = np.linalg.norm(direction)
        if n == 0:
            continue
        e = math.copysign(1.0, float(u[a])) * direction / n
        p = data.site_xpos[sid] + style.arrow_offset * e
        tip = p + e * style.arrow_length * frac
        sat = u[a] >= hi[a] - 1e-9 or u[a] <= lo[a] + 1e-9
        rgba = (np.array([1.0, 0.1, 0.1, 1.0], dtype=np.float32) if sat else
                np.array([1.0, 0.9 - 0.6 * frac, 0.2, 1.0], dtype=np.float32))
        width = style.arrow_width * min(1.0, frac / 0.25)  # short arrows: thinner heads
        _connector(scene, mujoco.mjtGeom.mjGEOM_ARROW, width, p, tip, rgba)
