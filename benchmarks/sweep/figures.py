"""The figures of a sweep (:mod:`benchmarks.sweep.aggregate`): the paper's Figs. 1-2 and the energy
chart, drawn from the jobs' time series and metrics; their layouts planned ahead in the sweep's
worker (:func:`draw_ahead`, :mod:`benchmarks.sweep.figure_layout`) and their files written in up to
three processes (:func:`write_figures`).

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
import os
import sys
import threading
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
    load_jobs,
    read_cached,
    swept_keys,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["FIG1_PANELS", "FIGURE_FILES", "write_figures", "draw_ahead", "plan_ahead",
           "prepare_figures"]


def save_fig(fig, path: Path, bbox=None) -> None:
    """``fig`` into ``path`` (PNG at 150 dpi, or PDF), cropped to its tight bbox, or to
    ``bbox`` where its layout was planned ahead (:func:`benchmarks.sweep.figure_layout.save`: the
    same bytes)."""
    from benchmarks.sweep.figure_layout import save
    from vmsctl.jobs.jobfiles import write_atomic

    buf = io.BytesIO()
    save(fig, buf, path.suffix.lstrip("."), bbox)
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


#: figures made ahead of need by :func:`prepare_figures`, keyed by their ``plt.subplots``
#: arguments
_READY: dict[tuple, list] = {}


def _layout_key(args: tuple, kwargs: dict) -> tuple:
    return args, tuple(sorted(kwargs.items()))


def _subplots(args: tuple, kwargs: dict):
    """``plt.subplots(*args, **kwargs)``, or a figure :func:`prepare_figures` made with them."""
    ready = _READY.get(_layout_key(args, kwargs))
    if ready:
        return ready.pop()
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


#: tight_layout's rect of Figs. 1-2, a function of the figure (figure_layout.tight_layout)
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


#: the layouts of Figs. 1 and 2 and the ticks made ahead for each of their axes: (x major,
#: y major, y minor); Fig. 1's log axes draw ~40-50 minor ticks each, a 20 s run's x axis 11
_PREPARED = ((len(FIG1_PANELS), 2, 2.8, (12, 10, 48)), (2, 2, 3.6, (12, 10, 0)))


def prepare_figures() -> None:
    """Make Fig. 1's and Fig. 2's empty figures and their axes' tick objects ahead of need (the
    sweep's worker does it while the jobs run, :mod:`benchmarks.sweep.worker`). Making the
    ~400 ticks of Fig. 1 is about half of building it (measured 0.45-0.68 s -> 0.22-0.27 s CPU,
    incl. its ``tight_layout``). A tick made ahead is the object a draw would make
    (``Axis.get_major_ticks``: from the axis' tick parameters, which later ``set_tick_params``
    calls, e.g. ``grid``, apply to made and new ticks alike); ticks a draw does not need stay
    unused. The figures' bytes are the same (tested)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for npanels, ncols, row_height, (xmaj, ymaj, ymin) in _PREPARED:
        args, kwargs = _panels_layout(npanels, ncols, row_height)
        fig, axes = plt.subplots(*args, **kwargs)
        for ax in axes.flat:
            ax.xaxis.get_major_ticks(xmaj)
            ax.yaxis.get_major_ticks(ymaj)
            if ymin:
                ax.yaxis.get_minor_ticks(ymin)
        _READY.setdefault(_layout_key(args, kwargs), []).append((fig, axes))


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


class _Figures:
    """The figures of one :func:`write_figures` call, each built on first use, in whichever
    process asks (a child forked later inherits what is built), and laid out by its layout
    planned ahead where that still holds (:func:`benchmarks.sweep.figure_layout.apply`), else by
    its ``tight_layout`` as the serial path does."""

    def __init__(self, inputs: tuple, out_dir: Path, ahead: dict | None) -> None:
        self._inputs, self._out, self._ahead = inputs, out_dir, ahead or {}
        self._built: dict[str, tuple] = {}  # name -> (figure, crop boxes or None)
        self._laid: set[str] = set()

    def planned(self, name: str) -> bool:
        """Build figure ``name``; True if its planned layout holds."""
        from benchmarks.sweep import figure_layout

        if name not in self._built:
            fig = _build(name, *self._inputs)
            self._built[name] = (fig, figure_layout.apply(fig, self._ahead.get(name)))
        return self._built[name][1] is not None

    def saves(self, files) -> list:
        """``(figure, path, crop box or None)`` per file of ``files``, laid out."""
        from benchmarks.sweep import figure_layout

        out = []
        for f in files:
            name = next(n for n, (fs, _) in _FIGURES.items() if f in fs)
            if not self.planned(name) and name not in self._laid:
                figure_layout.tight_layout(self._built[name][0], _FIGURES[name][1])
            self._laid.add(name)
            fig, boxes = self._built[name]
            out.append((fig, self._out / f, (boxes or {}).get(Path(f).suffix.lstrip("."))))
        return out

    def close(self) -> None:
        import matplotlib.pyplot as plt

        for fig, _ in self._built.values():
            plt.close(fig)


def write_figures(jobs: list[Job], out_dir: Path, cache: FileCache | None = None,
                  parallel: bool = False, ahead: dict | None = None) -> list[Path]:
    """fig1.png/.pdf, fig2.png/.pdf and energy.png in ``out_dir``; returns the paths.

    ``ahead``: the figures' layouts planned before the last job ended (:func:`draw_ahead`); a
    figure whose layout key is unchanged is laid out and cropped by its plan: one drawing pass
    per file instead of four (:mod:`benchmarks.sweep.figure_layout`; the same bytes, tested).
    ``parallel``: the files are drawn in three processes, this one Fig. 1's PNG, a child
    Fig. 1's PDF, another Fig. 2, the energy chart beside the shorter; else the PDFs in one
    child (:func:`_save_figs`). Each figure is the same drawing calls on a figure of its own in
    any process, so the files are the same (PNG bytes equal; tested). Where no child can be
    started, or one fails, its files are drawn here."""
    import matplotlib

    matplotlib.use("Agg")

    figs = _Figures(_figure_inputs(jobs, cache), out_dir, ahead)
    try:
        if not parallel:
            _save_figs(figs.saves(FIGURE_FILES))
            return [out_dir / f for f in FIGURE_FILES]
        import matplotlib.backends.backend_pdf  # noqa: F401 - imported once, before the forks

        # Fig. 2 in one process (built once); the energy chart beside Fig. 1's PDF where
        # Fig. 1's layout was planned (cheap now), else beside Fig. 2 (Fig. 1's layout first)
        ours, fig2, pdf = ["fig1.png"], ["fig2.png", "fig2.pdf"], ["fig1.pdf"]
        (pdf if figs.planned("fig1") else fig2).append("energy.png")
        children = [_fork_files(figs, fig2)]
        saves = figs.saves(ours)  # laid out before the next fork: its child inherits it
        children.append(_fork_files(figs, pdf))
        _save_serially(saves)
        for pid, files in children:
            if pid < 0 or not _child_wrote(pid, [out_dir / f for f in files]):
                _save_serially(figs.saves(files))
    finally:
        figs.close()
    return [out_dir / f for f in FIGURE_FILES]


def _fork_files(figs: _Figures, files: list[str]) -> tuple[int, list[str]]:
    """``files`` drawn in a forked child (its pid, -1 if none started), and ``files``."""
    return _fork_call(lambda: _save_serially(figs.saves(files)), ", ".join(files)), files


def draw_ahead(root: str | Path, pending: str | Path, cache: FileCache | None = None) -> dict:
    """The layouts of the figures of ``root`` as they will be if the job of ``pending`` (just
    started, its ``.hydra`` files written) is the last, planned while it runs
    (:func:`benchmarks.sweep.figure_layout.plan`): each figure built from the finished jobs' files
    and, for the pending job, its label and empty lines (the columns the others have, an
    energy of 0). ``{figure name: Layout}``; empty where there is nothing to plan.
    :func:`write_figures` uses a layout only if the finished figure's key is the planned one."""
    return dict(plan_ahead(root, pending, cache))


def plan_ahead(root: str | Path, pending: str | Path, cache: FileCache | None = None):
    """:func:`draw_ahead` one figure at a time: yields ``(name, Layout)``, Fig. 1 first."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from benchmarks.sweep import figure_layout

    jobs = load_jobs(root, cache)
    target = Path(pending).resolve()
    job = next((j for j in jobs if j.dir.resolve() == target), None)
    jobs_ts = [(j, df) for j, df in _timeseries(jobs, cache) if j is not job]
    if job is None or not jobs_ts:
        return
    columns = list(dict.fromkeys(c for _, df in jobs_ts for c in df.columns))
    empty = pd.DataFrame({c: pd.Series(dtype=float) for c in columns})
    jobs_ts.append((job, empty))
    jobs_ts.sort(key=lambda p: (law_rank(p[0].controller), p[0].num))
    inputs = _figure_inputs(jobs, jobs_ts=jobs_ts)
    for name, (files, rect) in _FIGURES.items():
        fig = _build(name, *inputs)
        try:
            layout = figure_layout.plan(fig, rect, tuple(Path(f).suffix.lstrip(".")
                                                         for f in files))
        finally:
            plt.close(fig)
        yield name, layout


def _can_fork() -> bool:
    """``os.fork`` is there and safe: Linux (not macOS), and no other thread runs (a lock one
    of them holds would stay held in the child)."""
    return hasattr(os, "fork") and sys.platform.startswith("linux") \
        and threading.active_count() == 1


def _fork_call(fn, what: str) -> int:
    """Run ``fn()`` in a forked child process (which ends with exit status 0 if ``fn``
    returned, 1 if it raised); returns the child's pid, or -1 where none was started
    (:func:`_can_fork` false, or ``os.fork`` failed): the caller then does the work itself."""
    if not _can_fork():
        return -1
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        pid = os.fork()
    except OSError:
        return -1
    if pid == 0:  # pragma: no cover - the child (coverage does not follow it)
        code = 0
        try:
            fn()
        except BaseException as exc:  # the parent does the work instead
            print(f"vmsctl: {what} in a child process failed ({exc!r}); the parent "
                  "writes them", file=sys.stderr, flush=True)
            code = 1
        os._exit(code)
    return pid


def _child_wrote(pid: int, paths) -> bool:
    """Wait for child ``pid``; True if it ended with status 0 and every path is a file."""
    _, status = os.waitpid(pid, 0)
    return status == 0 and all(Path(p).is_file() for p in paths)


def _save_serially(saves: list) -> None:
    for fig, path, bbox in saves:
        save_fig(fig, path, bbox)


def _save_figs(saves: list) -> None:
    """Save each ``(figure, path, crop box or None)`` of ``saves`` (:func:`save_fig`); the
    PDFs in a forked child process while this one writes the PNGs (the two formats draw the
    same figure independently, so on two cores the figures take about the PNGs' time instead
    of the sum). The files are the ones
    :func:`save_fig` writes one by one. Where ``os.fork`` is missing (or unsafe: macOS, other
    threads running), or the child fails, this process writes them itself."""
    pdfs = [(f, p, b) for f, p, b in saves if p.suffix == ".pdf"]
    pid = -1
    if pdfs and _can_fork():
        import matplotlib.backends.backend_pdf  # noqa: F401 - imported before the fork

        pid = _fork_call(lambda: _save_serially(pdfs), "PDF figures")
    if pid < 0:
        _save_serially(saves)
        return
    _save_serially([(f, p, b) for f, p, b in saves if p.suffix != ".pdf"])
    if not _child_wrote(pid, [p for _, p, _ in pdfs]):
        _save_serially(pdfs)
