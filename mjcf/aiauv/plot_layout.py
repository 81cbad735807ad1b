"""Draw the thruster layout of mjcf/aiauv/aiauv.xml at keyframe c_shape (top and side view).

Every position and axis is read from MuJoCo (``site_xpos``, ``site_xmat``, ``geom_xpos``,
``geom_xmat``) after ``mj_forward`` at the keyframe, so the picture is the model, not a sketch.

    python mjcf/aiauv/plot_layout.py [--model mjcf/aiauv/aiauv.xml] [--out
    mjcf/aiauv/thruster_layout.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
ARROW = 0.35  # m drawn per thruster (length of the arrow, not its force)
COLORS = {"surge": "tab:red", "sway": "tab:green", "heave": "tab:blue"}


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull (Andrew's monotone chain) of 2-D points, counter-clockwise."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (x1, y1), (x2, y2) = out[-2], out[-1]
                if (x2 - x1) * (p[1] - y1) - (y2 - y1) * (p[0] - x1) > 0:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def _cylinder_outline(center, R, radius, half_len, axes) -> np.ndarray:
    """Orthographic outline of a cylinder (axis = R's z) in the plane of world ``axes``."""
    t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    ring = np.stack([radius * np.cos(t), radius * np.sin(t), np.zeros_like(t)], axis=1)
    pts = []
    for s in (-half_len, half_len):
        local = ring + np.array([0.0, 0.0, s])
        pts.append(center + local @ R.T)
    pts = np.concatenate(pts)[:, axes]
    return _hull_2d(pts)


def plot(model_path: Path, out: Path, keyframe: str = "c_shape") -> None:
    m = mujoco.MjModel.from_xml_path(str(model_path))
    d = mujoco.MjData(m)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, keyframe)
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)

    views = [
        ("top view (x-y), looking down", (0, 1), "y [m]"),
        ("side view (x-z), looking along +y", (0, 2), "z [m]"),
        ("side view (y-z), looking along -x", (1, 2), "z [m]"),
    ]
    fig = plt.figure(figsize=(14, 7.5))
    grid = fig.add_gridspec(2, 2, width_ratios=[1, 1.6])
    axs = [fig.add_subplot(grid[:, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])]
    for ax, (title, axes, ylabel) in zip(axs, views, strict=True):
        ix = list(axes)
        for g in range(m.ngeom):
            if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CYLINDER:
                continue
            poly = _cylinder_outline(d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3),
                                     m.geom_size[g][0], m.geom_size[g][1], ix)
            ax.fill(poly[:, 0], poly[:, 1], fc=(0.95, 0.75, 0.1, 0.3), ec="0.5", lw=0.7)
            if axes == (0, 1):
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
                c = d.geom_xpos[g]
                ax.text(c[0], c[1], name.replace("hull", "L"), fontsize=7, ha="center",
                        va="center", color="0.35")
        for b in range(1, m.nbody):  # joints sit at the child bodies' origins
            if m.body_jntnum[b] and m.jnt_type[m.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_HINGE:
                ax.plot(*d.xpos[b][ix], "o", ms=3, color="k")
        for sname, marker in (("base", "s"), ("ee", "*")):
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, sname)
            p = d.site_xpos[sid][ix]
            ax.plot(*p, marker, ms=10, color="purple")
            ax.annotate(f"site {sname}", p, xytext=(-14, -16), textcoords="offset points",
                        fontsize=8, color="purple")
        labels: list[tuple[np.ndarray, str, str]] = []
        for a in range(m.nu):
            if m.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_SITE:
                continue
            sid = m.actuator_trnid[a, 0]
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
            kind = next((k for k in COLORS if k in name), "surge")
            p2 = d.site_xpos[sid][ix]
            z2 = d.site_xmat[sid].reshape(3, 3)[:, 2][ix]
            if np.linalg.norm(z2) < 1e-9:  # axis normal to the view: a circled dot
                ax.plot(*p2, "o", ms=9, mfc="none", mec=COLORS[kind], mew=2)
                ax.plot(*p2, ".", ms=5, color=COLORS[kind])
            else:
                ax.annotate("", xy=p2 + ARROW * z2, xytext=p2,
                            arrowprops={"arrowstyle": "-|>", "color": COLORS[kind], "lw": 2})
            labels.append((p2, name.removeprefix("thr_"), COLORS[kind]))
        # thrusters that coincide in this projection share one label block
        placed: list[tuple[np.ndarray, int]] = []
        for p2, lab, col in labels:
            n = sum(1 for q, _ in placed if np.linalg.norm(q - p2) < 0.05)
            placed.append((p2, n))
            ax.annotate(lab, p2, xytext=(8, 6 + 11 * n), textcoords="offset points",
                        fontsize=8, color=col)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("xyz"[axes[0]] + " [m]")
        ax.set_ylabel(ylabel)
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3)
    for ax in axs[1:]:
        ax.set_ylim(-0.35, 0.5)
    handles = [plt.Line2D([], [], color=c, lw=2, label=k) for k, c in COLORS.items()]
    handles.append(plt.Line2D([], [], ls="", marker="o", color="k", ms=4, label="joint"))
    axs[0].legend(handles=handles, loc="lower right", fontsize=8)
    fig.suptitle(f"{model_path.name} at keyframe {keyframe!r}: 7 thrusters "
                 f"(arrows: positive thrust direction, {ARROW} m long; circle: axis out of page)")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", type=Path, default=HERE / "aiauv.xml")
    ap.add_argument("--out", type=Path, default=HERE / "thruster_layout.png")
    ap.add_argument("--keyframe", default="c_shape")
    a = ap.parse_args(argv)
    plot(a.model, a.out, a.keyframe)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
