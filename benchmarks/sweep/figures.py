"""The figures of a sweep (:mod:`benchmarks.sweep.aggregate`): the paper's Figs. 1-2 and the energy
chart, drawn from the jobs' time series and metrics (:func:`write_figures`).

- ``fig1.png``/``.pdf`` (the paper's Fig. 1): two-norms of the end-effector and base position
  and orientation errors and one-norms of the active and inactive joint errors vs time;
- ``fig2.png``/``.pdf`` (Fig. 2): one-norms of the thruster forces and joint torques vs time;
- ``energy.png``: the energy proxy sum_k u[k]^2 dt per law, thrusters and joints.

One line per job, coloured by law; its label is the law (plus the other swept values where a
law has several jobs); the overrides every job shares are the figures' subtitle.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

from benchmarks.sweep.jobs import (
    COLOURS,
    NOT_EXPERIMENT,
    STYLES,
    FileCache,
    Job,
    display_value,
    dotted_get,
    experiment_keys,
    law_rank,
    read_cached,
    swept_keys,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["FIG1_PANELS", "FIGURE_FILES", "save_fig", "write_figures"]


#: the resolution of the PNGs (``savefig(dpi=...)``)
DPI = 150


def save_fig(fig, path: Path) -> None:
    """``fig`` into ``path`` (PNG at :data:`DPI`, or PDF), cropped to its tight bbox
    (``savefig(bbox_inches="tight")``), written atomically."""
    from vmsctl.jobs.jobfiles import write_atomic

    buf = io.BytesIO()
    fig.savefig(buf, format=path.suffix.lstrip("."), dpi=DPI, bbox_inches="tight")
    write_atomic(path, buf.getvalue())


def _common_overrides(jobs: list[Job]) -> str:
    """``key=value, ...`` of the experiment keys every job shares (the figures' subtitle)."""
    varying = set(swept_keys(jobs))
    parts = []
    for k in experiment_keys(jobs):
        if k in varying or k in ("controller", "controller.name"):
            continue
        vals = {j.overrides.get(k) for j in jobs}
        if len(vals) == 1 and None not in vals:
            parts.append(f"{k}={display_value(vals.pop())}")
    return ", ".join(parts)


def _labels(jobs: list[Job]) -> dict[Path, str]:
    keys = [k for k in swept_keys(jobs) if k not in ("controller", "controller.name")
            and k not in NOT_EXPERIMENT]
    per_law: dict[str, int] = {}
    for j in jobs:
        per_law[j.controller] = per_law.get(j.controller, 0) + 1
    out = {}
    for j in jobs:
        label = j.controller
        if per_law[j.controller] > 1 and keys:
            label += " (" + ", ".join(f"{k}={display_value(j.overrides.get(k, ''))}"
                                      for k in keys) + ")"
        out[j.dir] = label
    return out


def _timeseries(jobs: list[Job], cache: FileCache | None = None) -> list[tuple[Job, pd.DataFrame]]:
    import pandas as pd

    out = []
    for j in sorted(jobs, key=lambda j: (law_rank(j.controller), j.num)):
        f = j.dir / "timeseries.csv.gz"
        if f.is_file():
            try:
                df = read_cached(cache, f, pd.read_csv, fresh=False)  # plotting does not modify it
            except (pd.errors.EmptyDataError, OSError):
                continue
            if len(df) and "t" in df:
                out.append((j, df))
    return out


def _style(jobs_ts, labels):
    """(colour, linestyle, label) per job: colour by law, linestyle by job within the law."""
    seen: dict[str, int] = {}
    out = {}
    for k, (j, _) in enumerate(jobs_ts):
        i = seen.get(j.controller, 0)
        seen[j.controller] = i + 1
        out[j.dir] = (COLOURS.get(j.controller, f"C{4 + k % 6}"), STYLES[i % len(STYLES)],
                      labels[j.dir])
    return out


def _panels_layout(npanels: int, ncols: int, row_height: float) -> tuple[tuple, dict]:
    """``plt.subplots``' arguments for ``npanels`` panels in ``ncols`` columns."""
    nrows = math.ceil(npanels / ncols)
    return (nrows, ncols), {"figsize": (6.0 * ncols, row_height * nrows), "sharex": True,
                            "squeeze": False}


def _subplots(args: tuple, kwargs: dict):
    """``plt.subplots(*args, **kwargs)``."""
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def _plot_panels(jobs_ts, labels, panels, ncols, title, transient, row_height=2.8,
                 layout=True):
    """One panel per ``(column, y label, log)`` of ``panels``, a line per job in each;
    ``layout=False``: the figure before its ``tight_layout(rect=panels_rect(fig))``."""
    import matplotlib

    matplotlib.use("Agg")

    fig, axes = _subplots(*_panels_layout(len(panels), ncols, row_height))
    style = _style(jobs_ts, labels)
    for ax, (col, ylabel, log) in zip(axes.flat, panels, strict=False):
        positive = False
        for j, df in jobs_ts:
            if col not in df:
                continue
            c, ls, lab = style[j.dir]
            ax.plot(df["t"], df[col], color=c, linestyle=ls, linewidth=1.0, label=lab)
            positive |= bool((df[col] > 0).any())
        if log and positive:
            ax.set_yscale("log")
        if transient is not None:
            ax.axvline(transient, color="0.6", linewidth=0.8, linestyle=":")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="major", alpha=0.3)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    _legend_and_title(fig, axes, title)
    if layout:
        fig.tight_layout(rect=panels_rect(fig))
    return fig


def _legend_and_title(fig, axes, title: str) -> None:
    """The title at the figure's top and the legend (rows of four entries) just below it, both
    inside the figure; ``tight_layout(rect=panels_rect(fig))`` lays the panels out below them,
    at the same distance for every figure height (no empty band)."""
    height = fig.get_size_inches()[1]
    handles, labs = axes.flat[0].get_legend_handles_labels()
    fig.suptitle(title, y=1.0, va="top")
    if handles:
        fig.legend(handles, labs, loc="upper center", ncol=min(4, len(handles)),
                   bbox_to_anchor=(0.5, 1.0 - _title_in(title) / height), frameon=False)


def _title_in(title: str) -> float:
    """The height (inches) of the suptitle's lines (12 pt at 1.2 line spacing) and a pad."""
    return 0.05 + 0.2 * (title.count("\n") + 1)


def panels_rect(fig) -> tuple:
    """tight_layout's rect of a panels figure (Figs. 1-2): the height of its legend's rows
    (0.27 in each) off the top; tight_layout itself keeps the panels below the suptitle
    (matplotlib >= 3.6), whose height is therefore not reserved twice."""
    height = fig.get_size_inches()[1]
    n = len(fig.legends[0].get_texts()) if fig.legends else 0
    rows = math.ceil(n / 4) if n else 0
    return (0, 0, 1, 1.0 - 0.27 * rows / height)


#: tight_layout's rect of Figs. 1-2, a function of the figure (:func:`_tight_layout`)
_PANELS_RECT = panels_rect


def _transient(jobs: list[Job]) -> float | None:
    ts = {dotted_get(j.config, "scenario.transient") for j in jobs}
    ts.discard(None)
    return float(ts.pop()) if len(ts) == 1 else None


#: Fig. 1's panels: (time-series column, y label, log scale); a position-only task
#: (``ee_position``, ``base_position``) fills only its position panel
FIG1_PANELS = (
    ("ee_pos_err", "end-effector position\nerror, 2-norm (m)", True),
    ("ee_ori_err", "end-effector orientation\nerror, 2-norm", True),
    ("base_pos_err", "base position\nerror, 2-norm (m)", True),
    ("base_ori_err", "base orientation\nerror, 2-norm", True),
    ("joint_active_err_l1", "active joint errors,\n1-norm (rad)", True),
    ("joint_inactive_err_l1", "inactive joint errors,\n1-norm (rad)", True),
)


def _fig1(jobs_ts, labels, sub: str, transient, layout=True):
    return _plot_panels(jobs_ts, labels, list(FIG1_PANELS), 2,
                        "Task errors (cf. Dyrhaug et al. 2023, Fig. 1)" + sub, transient,
                        layout=layout)


def _fig2(jobs_ts, labels, sub: str, transient, layout=True):
    return _plot_panels(jobs_ts, labels, [
        ("thrust_l1", "thruster forces,\n1-norm (N)", False),
        ("torque_l1", "joint torques,\n1-norm (N m)", False),
    ], 2, "Control inputs (cf. Dyrhaug et al. 2023, Fig. 2)" + sub, transient, row_height=3.6,
        layout=layout)


def _energy_fig(jobs: list[Job], labels, sub: str, layout=True):
    """The energy bar chart, ours only (the paper gives no numbers); ``layout=False``: before
    its ``tight_layout()``."""
    import matplotlib.pyplot as plt

    ordered = sorted(jobs, key=lambda j: (law_rank(j.controller), j.num))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    names = [labels[j.dir] for j in ordered]
    for ax, key, unit in ((axes[0], "energy_thrusters", "N^2 s"),
                          (axes[1], "energy_joints", "(N m)^2 s")):
        vals = [j.metrics.get(key) for j in ordered]
        vals = [float(v) if isinstance(v, int | float) and math.isfinite(v) else 0.0
                for v in vals]
        ax.bar(range(len(vals)), vals,
               color=[COLOURS.get(j.controller, "C7") for j in ordered])
        ax.set_xticks(range(len(vals)), names, rotation=30, ha="right")
        ax.set_ylabel(f"{key.replace('_', ' ')} ({unit})")
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Energy proxy sum_k u[k]^2 dt" + sub)
    if layout:
        fig.tight_layout()
    return fig


#: the figure files, in the order they are written
FIGURE_FILES = ("fig1.png", "fig1.pdf", "fig2.png", "fig2.pdf", "energy.png")
#: each figure's name, files and ``tight_layout`` rect (None: the default)
_FIGURES = {"fig1": (FIGURE_FILES[:2], panels_rect), "fig2": (FIGURE_FILES[2:4], panels_rect),
            "energy": (FIGURE_FILES[4:], None)}


def _build(name: str, jobs: list[Job], jobs_ts, labels, sub: str, transient):
    """Figure ``name`` of :data:`_FIGURES`, before its layout."""
    if name == "fig1":
        return _fig1(jobs_ts, labels, sub, transient, layout=False)
    if name == "fig2":
        return _fig2(jobs_ts, labels, sub, transient, layout=False)
    return _energy_fig(jobs, labels, sub, layout=False)


def _figure_inputs(jobs: list[Job], cache: FileCache | None = None, jobs_ts=None) -> tuple:
    """What :func:`_build` draws from: ``(jobs, jobs_ts, labels, subtitle, transient)``."""
    common = _common_overrides(jobs)
    if jobs_ts is None:
        jobs_ts = _timeseries(jobs, cache)
    return jobs, jobs_ts, _labels(jobs), f"\n{common}" if common else "", _transient(jobs)


def _tight_layout(fig, rect) -> None:
    """``fig.tight_layout`` as the figure's builder asks (``rect`` None: the default; a
    function: the rect it gives for ``fig``)."""
    if callable(rect):
        rect = rect(fig)
    if rect is None:
        fig.tight_layout()
    else:
        fig.tight_layout(rect=rect)


def write_figures(jobs: list[Job], out_dir: Path, cache: FileCache | None = None,
                  parallel: bool = False, ahead: dict | None = None) -> list[Path]:
    """fig1.png/.pdf, fig2.png/.pdf and energy.png in ``out_dir``; returns the paths.

    Each figure is built once, laid out by matplotlib's ``tight_layout`` and saved
    (:func:`_save_fig`: ``savefig(bbox_inches="tight")``) in this process, one file after
    the other. ``parallel`` and ``ahead`` are accepted for the callers of earlier versions
    (the forked drawing processes and the layouts planned ahead are gone) and change
    nothing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    inputs = _figure_inputs(jobs, cache)
    for name, (files, rect) in _FIGURES.items():
        fig = _build(name, *inputs)
        try:
            _tight_layout(fig, rect)
            for f in files:
                save_fig(fig, out_dir / f)
        finally:
            plt.close(fig)
    return [out_dir / f for f in FIGURE_FILES]
