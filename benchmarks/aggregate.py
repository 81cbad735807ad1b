"""Aggregate a sweep into the paper's Table 2 and Figs. 1-2: ``python -m benchmarks.aggregate DIR``.

Reads every job dir under DIR (a dir holding ``.hydra/config.yaml``; its ``.hydra/overrides.yaml``
and ``metrics.json``, and ``timeseries.csv.gz`` for the figures) and writes into DIR:

- ``table2.csv``, ``table2.md``, ``table2.tex``: one row per job, grouped by the swept keys,
  with the paper's Table 2 row (``source=paper``, SPEC §4) after ours for each law; rows in the
  order standard, hydrodynamic, smc, csma (then any other law). Columns: ``source, controller,
  equation, model_error, disturbance``, every other override that changes the experiment
  (:func:`experiment_keys`: swept or the same in every job, e.g. ``scenario=short`` or
  ``scenario.tasks``, lists shown as ``a, b, c``), ``status``, the six Table 2
  metrics, ``energy_thrusters, energy_joints``, ``pos_rate`` (the steady-state decay rate of the
  ee position error, 1/s, :func:`vmsctl.simulate.compute_metrics`; the gate's statistic of
  SMC), ``warnings`` (the kinds of the run's warnings,
  :func:`vmsctl.diagnostics.warning_tags`; the lines themselves are listed under table2.md and
  printed after the table) (the CSV adds ``job`` and ``message``). A
  diverged/failed job keeps its row, with its status and NaN metrics it could not compute; a job
  dir without ``metrics.json`` (killed) has status ``missing``.
- ``fig1.png``/``.pdf`` (the paper's Fig. 1): two-norms of the end-effector and base position
  and orientation errors and one-norms of the active and inactive joint errors vs time;
- ``fig2.png``/``.pdf`` (Fig. 2): one-norms of the thruster forces and joint torques vs time;
- ``energy.png``: the energy proxy sum_k u[k]^2 dt per law, thrusters and joints.

One line per job; the line's label is the law (plus the other swept values where a law has
several jobs); overrides every job shares are the figures' subtitle. The table is printed to
the console. A Hydra callback (:class:`AggregateCallback`, set in ``conf/config.yaml``) runs
this at the end of a multirun: for Table 2 in a worker process forked at the sweep's start,
which has read the jobs' files, made the figures' empty axes and planned their layouts while
the jobs ran (:mod:`benchmarks.aggregate_worker`, :func:`draw_ahead`); the files are the same.
"""

from __future__ import annotations

import argparse
import copy
import io
import json
import math
import os
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from vmsctl.diagnostics import warning_tags

if TYPE_CHECKING:  # pandas is imported where tables are built: every job imports this
    import pandas as pd  # module (the Hydra callback), and most never aggregate

__all__ = ["aggregate", "write_aggregate", "load_jobs", "load_job", "FileCache", "build_table",
           "AggregateCallback", "PAPER_TABLE2", "experiment_keys", "display_value",
           "FIG1_PANELS", "FIGURE_FILES", "write_figures", "draw_ahead", "plan_ahead",
           "expected_jobs", "warning_notes", "TABLE_COLUMNS", "METRIC_COLUMNS", "LAW_ORDER",
           "main"]

LAW_ORDER = ("standard", "hydrodynamic", "smc", "csma")
EQUATIONS = {"standard": "(12)", "hydrodynamic": "(13)", "smc": "(14)", "csma": "(16)"}
METRIC_COLUMNS = ("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max", "ori_std",
                  "energy_thrusters", "energy_joints", "pos_rate")
#: fixed columns; swept keys other than controller/model_error/disturbance go after ``disturbance``
TABLE_COLUMNS = ("source", "controller", "equation", "model_error", "disturbance", "status",
                 *METRIC_COLUMNS)

#: Dyrhaug et al. (2023), Table 2 (SPEC §4): steady-state end-effector pose error two-norms under
#: a 40 % error in M and C and f = 1. The paper gives no energy numbers (NaN here).
PAPER_TABLE2 = {
    "standard": (1.56, 1.65, 0.60, 1.03e-2, 1.09e-2, 4.16e-4),
    "hydrodynamic": (1.50, 1.61, 0.78, 1.03e-2, 1.08e-2, 3.81e-4),
    "smc": (0.07, 0.16, 0.15, 0.13e-2, 0.16e-2, 1.25e-4),
    "csma": (0.24, 0.30, 0.23, 0.16e-2, 0.18e-2, 0.86e-4),
}

#: swept keys the fixed columns already show
_COVERED = ("controller", "controller.name", "model_error", "model_error.name", "disturbance",
            "disturbance.name")
_COLOURS = {"standard": "C0", "hydrodynamic": "C1", "smc": "C2", "csma": "C3"}
_STYLES = ("-", "--", ":", "-.")


# ---------------------------------------------------------------------------- reading jobs
@dataclass
class Job:
    dir: Path
    config: dict  # resolved job config
    overrides: dict[str, str]  # key -> value, hydra.* excluded
    metrics: dict
    num: int

    @property
    def controller(self) -> str:
        return str(self.metrics.get("controller") or _get(self.config, "controller.name") or "?")


def _get(d: dict, dotted: str, default: Any = None) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return default
        d = d[part]
    return d


def _parse_overrides(lines: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in lines:
        line = str(line)
        if line.startswith("~") or "=" not in line:
            continue
        key, value = line.split("=", 1)
        key = key.lstrip("+")
        if key.startswith("hydra.") or key.startswith("hydra/"):
            continue
        out[key] = value
    return out


class FileCache:
    """Parsed files kept between reads, each keyed by its path and (inode, size, mtime): a file
    written again (atomically, so a new inode) is parsed again. The sweep's figure worker
    (:mod:`benchmarks.aggregate_worker`) reads each job's files as the job ends, so that the
    aggregation at the sweep's end parses only what changed; the results are the same as
    reading every file at the end."""

    def __init__(self) -> None:
        self._files: dict[str, tuple[tuple[int, int, int], Any]] = {}

    def get(self, path: Path, parse, fresh: bool = True) -> Any:
        """``parse(path)``, or its kept result if ``path`` is unchanged (a deep copy unless
        ``fresh=False``: for results nobody modifies, e.g. the time-series frames)."""
        st = os.stat(path)
        key = (st.st_ino, st.st_size, st.st_mtime_ns)
        kept = self._files.get(str(path))
        if kept is None or kept[0] != key:
            kept = (key, parse(path))
            self._files[str(path)] = kept
        return copy.deepcopy(kept[1]) if fresh else kept[1]


def _read(cache: FileCache | None, path: Path, parse, fresh: bool = True) -> Any:
    return parse(path) if cache is None else cache.get(path, parse, fresh)


def _json_file(path: Path) -> Any:
    return json.loads(Path(path).read_text())


def _yaml_container(path: Path) -> Any:
    return OmegaConf.to_container(OmegaConf.load(path))


def _config_file(path: Path) -> dict:
    raw = OmegaConf.load(path)
    try:
        return OmegaConf.to_container(raw, resolve=True)
    except Exception:  # an interpolation only Hydra could resolve
        return OmegaConf.to_container(raw, resolve=False)


def _job_num_file(path: Path) -> int | None:
    num = OmegaConf.select(OmegaConf.load(path), "hydra.job.num", default=None)
    return None if num is None else int(num)


def _load_config(job_dir: Path, metrics: dict, cache: FileCache | None = None) -> dict:
    cfg = _get(metrics, "provenance.config")
    if isinstance(cfg, dict):
        return cfg
    return _read(cache, job_dir / ".hydra" / "config.yaml", _config_file)


def _job_num(job_dir: Path, fallback: int, cache: FileCache | None = None) -> int:
    try:
        num = _read(cache, job_dir / ".hydra" / "hydra.yaml", _job_num_file)
        return fallback if num is None else num
    except Exception:
        return int(job_dir.name) if job_dir.name.isdigit() else fallback


def load_job(job_dir: Path, fallback_num: int, cache: FileCache | None = None) -> Job:
    """The :class:`Job` of one job dir (``fallback_num``: its number where its hydra.yaml
    gives none); ``cache``: a :class:`FileCache` to read its files through."""
    jd = Path(job_dir)
    mfile = jd / "metrics.json"
    if mfile.is_file():
        metrics = _read(cache, mfile, _json_file)
        metrics = {k: (math.nan if v is None and k in METRIC_COLUMNS else v)
                   for k, v in metrics.items()}
    else:
        metrics = {k: math.nan for k in METRIC_COLUMNS}
        metrics.update(status="missing", message="no metrics.json: the job did not finish")
    ofile = jd / ".hydra" / "overrides.yaml"
    ov = _read(cache, ofile, _yaml_container) if ofile.is_file() else []
    return Job(jd, _load_config(jd, metrics, cache), _parse_overrides(ov or []), metrics,
               _job_num(jd, fallback_num, cache))


def load_jobs(root: str | Path, cache: FileCache | None = None) -> list[Job]:
    """Every job dir under ``root`` (``root`` itself included), in job-number order;
    ``cache``: a :class:`FileCache` to read the files through (same jobs, fewer parses)."""
    root = Path(root)
    dirs = sorted({p.parent.parent for p in root.rglob(".hydra/config.yaml")})
    jobs = [load_job(jd, i, cache) for i, jd in enumerate(dirs)]
    jobs.sort(key=lambda j: (j.num, str(j.dir)))
    return jobs


def swept_keys(jobs: list[Job]) -> list[str]:
    """Override keys whose value differs between jobs, in first-seen order."""
    keys: list[str] = []
    for j in jobs:
        keys += [k for k in j.overrides if k not in keys]
    return [k for k in keys if len({j.overrides.get(k) for j in jobs}) > 1]


#: override keys that do not change the experiment (output, resume) or that only select a
#: preset whose keys show on their own (``experiment``)
_NOT_EXPERIMENT = ("quiet", "resume", "experiment")


def experiment_keys(jobs: list[Job]) -> list[str]:
    """Override keys of any job that change the experiment, in first-seen order: every key on
    the command line or in the sweep except ``hydra.*`` and :data:`_NOT_EXPERIMENT`, whether
    its value differs between jobs or not (a row run with ``scenario.tasks=[...]`` must not sit
    beside the paper's row as if it were the paper's experiment)."""
    keys: list[str] = []
    for j in jobs:
        keys += [k for k in j.overrides if k not in keys and k not in _NOT_EXPERIMENT]
    return keys


def display_value(value: str) -> str:
    """An override's value as a table cell: a list ``[a,b,c]`` as ``a, b, c``; else as is."""
    v = str(value).strip()
    if len(v) >= 2 and v[0] == "[" and v[-1] == "]":
        return ", ".join(p.strip().strip("'\"") for p in v[1:-1].split(",") if p.strip())
    return v


def _law_rank(name: str) -> tuple[int, str]:
    return (LAW_ORDER.index(name), "") if name in LAW_ORDER else (len(LAW_ORDER), name)


def _equation(name: str) -> str:
    if name in EQUATIONS:
        return EQUATIONS[name]
    try:
        from vmsctl.laws import LAWS

        return getattr(LAWS.get(name), "equation", "") or ""
    except ImportError:
        return ""


# ---------------------------------------------------------------------------- the table
def build_table(jobs: list[Job], with_paper: bool = True,
                root: str | Path | None = None) -> pd.DataFrame:
    """Table 2: our rows (one per job) with the paper's row after each law's rows; ``job`` is
    the job dir, relative to ``root`` if given."""
    extra = [k for k in experiment_keys(jobs) if k not in _COVERED]
    columns = [*TABLE_COLUMNS[:5], *extra, *TABLE_COLUMNS[5:], "warnings", "job", "message"]
    ours = sorted(jobs, key=lambda j: (_law_rank(j.controller), j.num))
    rows: list[dict] = []
    laws = []
    for j in ours:
        if j.controller not in laws:
            laws.append(j.controller)
    for law in laws:
        for j in (j for j in ours if j.controller == law):
            row = {
                "source": "vmsctl", "controller": law, "equation": _equation(law),
                "model_error": _get(j.config, "model_error.name", ""),
                "disturbance": _get(j.config, "disturbance.name", ""),
                "status": j.metrics.get("status", "?"),
                "job": os.path.relpath(j.dir, root) if root is not None else str(j.dir),
                "message": j.metrics.get("message", "") or "",
                "warnings": warning_tags(j.metrics.get("warnings")),
            }
            for k in extra:
                row[k] = display_value(j.overrides.get(k, ""))
            for k in METRIC_COLUMNS:
                v = j.metrics.get(k)
                row[k] = float(v) if isinstance(v, int | float) else math.nan
            rows.append(row)
        if with_paper and law in PAPER_TABLE2 and any(
                _paper_plant(j) for j in ours if j.controller == law):
            row = {"source": "paper", "controller": law, "equation": _equation(law),
                   "model_error": "paper", "disturbance": "paper", "status": "reported",
                   "job": "", "message": "Dyrhaug et al. (2023), Table 2", "warnings": ""}
            row.update({k: "" for k in extra})
            row.update(zip(METRIC_COLUMNS[:6], PAPER_TABLE2[law], strict=True))
            row.update(energy_thrusters=math.nan, energy_joints=math.nan, pos_rate=math.nan)
            rows.append(row)
    import pandas as pd

    return pd.DataFrame(rows, columns=columns)


def _paper_plant(job: Job) -> bool:
    """True for a job on the AIAUV (``plant.name`` aiauv or a variant ``aiauv_*``, or no plant
    name): the paper's rows describe the paper's vehicle, not the UVMS or the space plant."""
    name = str(_get(job.config, "plant.name", "aiauv") or "aiauv")
    return name == "aiauv" or name.startswith("aiauv_")


def warning_notes(jobs: list[Job], root: Path | None = None) -> list[str]:
    """``- law (job): warning: ...`` per warning of each job (the notes under table2.md)."""
    out = []
    for j in sorted(jobs, key=lambda j: (_law_rank(j.controller), j.num)):
        where = os.path.relpath(j.dir, root) if root is not None else str(j.dir)
        for w in j.metrics.get("warnings") or ():
            out.append(f"- {j.controller} ({where}): warning: {w}")
    return out


_FORMATS = {"pos_mean_cm": ".3f", "pos_max_cm": ".3f", "pos_std_mm": ".3f", "ori_mean": ".3e",
            "ori_max": ".3e", "ori_std": ".3e", "energy_thrusters": ".4g",
            "energy_joints": ".4g", "pos_rate": ".3f"}


def display_table(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` without job/message, numbers formatted as strings (paper's missing: blank)."""
    out = df.drop(columns=[c for c in ("job", "message") if c in df]).copy()
    for col, spec in _FORMATS.items():
        out[col] = [("" if src == "paper" else "nan") if not math.isfinite(v) else format(v, spec)
                    for v, src in zip(df[col], df["source"], strict=True)]
    return out.astype(str)


def _tabulate(df: pd.DataFrame, fmt: str) -> str:
    from tabulate import tabulate

    shown = display_table(df)
    align = ["right" if c in _FORMATS else "left" for c in shown.columns]
    return tabulate(shown, headers="keys", tablefmt=fmt, showindex=False, disable_numparse=True,
                    colalign=align)


def _markdown(df: pd.DataFrame) -> str:
    return _tabulate(df, "github")


def _latex(df: pd.DataFrame) -> str:
    return _tabulate(df, "latex_booktabs")


# ---------------------------------------------------------------------------- files
def _write_text(path: Path, text: str) -> None:
    from benchmarks.run import write_atomic

    write_atomic(path, text.encode("utf-8"))


def _save_fig(fig, path: Path, bbox=None) -> None:
    """``fig`` into ``path`` (PNG at 150 dpi, or PDF), cropped to its tight bbox, or to
    ``bbox`` where its layout was planned ahead (:func:`benchmarks.figure_layout.save`: the
    same bytes)."""
    from benchmarks.figure_layout import save
    from benchmarks.run import write_atomic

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
            and k not in _NOT_EXPERIMENT]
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
    for j in sorted(jobs, key=lambda j: (_law_rank(j.controller), j.num)):
        f = j.dir / "timeseries.csv.gz"
        if f.is_file():
            try:
                df = _read(cache, f, pd.read_csv, fresh=False)  # plotting does not modify it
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
        out[j.dir] = (_COLOURS.get(j.controller, f"C{4 + k % 6}"), _STYLES[i % len(_STYLES)],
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


#: tight_layout's rect of Figs. 1-2: the top 5 % for the legend and the title
_PANELS_RECT = (0, 0, 1, 0.95)


def _plot_panels(jobs_ts, labels, panels, ncols, title, transient, row_height=2.8,
                 layout=True):
    """One panel per ``(column, y label, log)`` of ``panels``, a line per job in each;
    ``layout=False``: the figure before its ``tight_layout(rect=_PANELS_RECT)``."""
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
    handles, labs = axes.flat[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labs, loc="upper center", ncol=min(4, len(handles)),
                   bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.suptitle(title, y=1.04)
    if layout:
        fig.tight_layout(rect=_PANELS_RECT)
    return fig


def _transient(jobs: list[Job]) -> float | None:
    ts = {_get(j.config, "scenario.transient") for j in jobs}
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
    sweep's worker does it while the jobs run, :mod:`benchmarks.aggregate_worker`). Making the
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

    ordered = sorted(jobs, key=lambda j: (_law_rank(j.controller), j.num))
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    names = [labels[j.dir] for j in ordered]
    for ax, key, unit in ((axes[0], "energy_thrusters", "N^2 s"),
                          (axes[1], "energy_joints", "(N m)^2 s")):
        vals = [j.metrics.get(key) for j in ordered]
        vals = [float(v) if isinstance(v, int | float) and math.isfinite(v) else 0.0
                for v in vals]
        ax.bar(range(len(vals)), vals,
               color=[_COLOURS.get(j.controller, "C7") for j in ordered])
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
_FIGURES = {"fig1": (FIGURE_FILES[:2], _PANELS_RECT), "fig2": (FIGURE_FILES[2:4], _PANELS_RECT),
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
    planned ahead where that still holds (:func:`benchmarks.figure_layout.apply`), else by
    its ``tight_layout`` as the serial path does."""

    def __init__(self, inputs: tuple, out_dir: Path, ahead: dict | None) -> None:
        self._inputs, self._out, self._ahead = inputs, out_dir, ahead or {}
        self._built: dict[str, tuple] = {}  # name -> (figure, crop boxes or None)
        self._laid: set[str] = set()

    def planned(self, name: str) -> bool:
        """Build figure ``name``; True if its planned layout holds."""
        from benchmarks import figure_layout

        if name not in self._built:
            fig = _build(name, *self._inputs)
            self._built[name] = (fig, figure_layout.apply(fig, self._ahead.get(name)))
        return self._built[name][1] is not None

    def saves(self, files) -> list:
        """``(figure, path, crop box or None)`` per file of ``files``, laid out."""
        from benchmarks import figure_layout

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
    per file instead of four (:mod:`benchmarks.figure_layout`; the same bytes, tested).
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
    (:func:`benchmarks.figure_layout.plan`): each figure built from the finished jobs' files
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

    from benchmarks import figure_layout

    jobs = load_jobs(root, cache)
    target = Path(pending).resolve()
    job = next((j for j in jobs if j.dir.resolve() == target), None)
    jobs_ts = [(j, df) for j, df in _timeseries(jobs, cache) if j is not job]
    if job is None or not jobs_ts:
        return
    columns = list(dict.fromkeys(c for _, df in jobs_ts for c in df.columns))
    empty = pd.DataFrame({c: pd.Series(dtype=float) for c in columns})
    jobs_ts.append((job, empty))
    jobs_ts.sort(key=lambda p: (_law_rank(p[0].controller), p[0].num))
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
        _save_fig(fig, path, bbox)


def _save_figs(saves: list) -> None:
    """Save each ``(figure, path, crop box or None)`` of ``saves`` (:func:`_save_fig`); the
    PDFs in a forked child process while this one writes the PNGs (the two formats draw the
    same figure independently, so on two cores the figures take about the PNGs' time instead
    of the sum). The files are the ones
    :func:`_save_fig` writes one by one. Where ``os.fork`` is missing (or unsafe: macOS, other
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


def aggregate(directory: str | Path, figures: bool = True, quiet: bool = False) -> pd.DataFrame:
    """Build table2.{csv,md,tex} (and the figures) in ``directory`` from its job dirs; print
    the table unless ``quiet``; return it (with ``job`` and ``message`` columns)."""
    df, text = write_aggregate(directory, figures)
    if not quiet:
        print(text, end="")
    return df


def write_aggregate(directory: str | Path, figures: bool = True, cache: FileCache | None = None,
                    parallel: bool = False, ahead: dict | None = None
                    ) -> tuple[pd.DataFrame, str]:
    """The files of :func:`aggregate`; returns the table and the text it prints. ``cache``:
    read the job dirs through a :class:`FileCache`; ``parallel``: draw the figures in two
    processes; ``ahead``: their layouts planned ahead (:func:`write_figures`)."""
    root = Path(directory)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory (expected a Hydra sweep dir)")
    jobs = load_jobs(root, cache)
    if not jobs:
        raise FileNotFoundError(f"{root}: no job dirs (no .hydra/config.yaml below it)")
    df = build_table(jobs, root=root)
    _write_text(root / "table2.csv", df.to_csv(index=False))
    md = _markdown(df)
    notes = [f"- {r.controller} ({r.job}): {r.status}: {r.message}"
             for r in df.itertuples() if r.source == "vmsctl" and r.status != "ok"]
    notes += warning_notes(jobs, root)
    header = ("Steady-state end-effector pose error two-norms (position in cm, std in mm; "
              "orientation: vector part of the error quaternion) and energy proxies; "
              "`paper` rows: Dyrhaug et al. (2023), Table 2.\n\n")
    _write_text(root / "table2.md", header + md + "\n" + ("\n" + "\n".join(notes) + "\n"
                                                          if notes else ""))
    _write_text(root / "table2.tex", f"% generated by benchmarks.aggregate from {root}\n"
                + _latex(df) + "\n")
    if figures:
        write_figures(jobs, root, cache, parallel, ahead)
    lines = [md, *notes, f"wrote {root}/table2.{{csv,md,tex}}" +
             (", fig1.{png,pdf}, fig2.{png,pdf}, energy.png" if figures else "")]
    return df, "".join(line + "\n" for line in lines)


# ---------------------------------------------------------------------------- Hydra callback
class AggregateCallback(Callback):
    """Runs :func:`aggregate` on the sweep dir at the end of a multirun (``conf/config.yaml``:
    ``hydra.callbacks.aggregate``). ``figures=false`` skips the figures.

    For Table 2 a worker process (:class:`benchmarks.aggregate_worker.AggregationWorker`) is
    forked at the sweep's start: it imports pandas and matplotlib and reads each job's files
    as the job ends (basic launcher: ``on_job_end`` runs in this process), then writes the
    tables and figures at the end, the figures in two processes. Its files are the ones
    :func:`aggregate` writes; where it cannot start or fails, :func:`aggregate` runs here.
    ``VMSCTL_AGGREGATE_WORKER=0`` switches it off."""

    def __init__(self, figures: bool = True, kind: str = "table2",
                 threshold_cm: float | None = None) -> None:
        self.figures = figures
        self.kind = kind  # table2 | robustness | montecarlo (benchmarks.robustness)
        self.threshold_cm = threshold_cm
        self._worker = None
        self._last_job: int | None = None

    def __getstate__(self) -> dict:
        # launchers that pickle the callbacks into their workers (joblib, submitit): the
        # worker belongs to this process only
        state = dict(self.__dict__)
        state["_worker"] = None
        return state

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        if self.kind != "table2":
            return
        from benchmarks.aggregate_worker import AggregationWorker

        self._worker = AggregationWorker.start(self.figures)
        jobs = expected_jobs(config) if self._worker is not None else None
        self._last_job = None if jobs is None else jobs - 1

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        if self._worker is not None and self.figures and self._last_job is not None \
                and OmegaConf.select(config, "hydra.job.num") == self._last_job:
            self._worker.draw_ahead(config.hydra.sweep.dir,
                                    OmegaConf.select(config, "hydra.runtime.output_dir"))

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        if self._worker is not None:
            self._worker.job_done(OmegaConf.select(config, "hydra.runtime.output_dir"))

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if self.kind != "table2":
            self._study(sweep_dir)
            return
        worker, self._worker = self._worker, None
        if worker is not None:
            text = worker.aggregate(sweep_dir, self.figures)
            if text is not None:
                print(text, end="", flush=True)
                return
        try:
            aggregate(sweep_dir, figures=self.figures)
        except Exception as exc:
            print(f"vmsctl: aggregation of {sweep_dir} failed ({type(exc).__name__}: {exc}); "
                  f"the job dirs are intact, rerun: python -m benchmarks.aggregate {sweep_dir}",
                  file=sys.stderr, flush=True)
            raise

    def _study(self, sweep_dir: Path) -> None:
        """``experiment=robustness`` / ``montecarlo``: see :mod:`benchmarks.robustness`."""
        from benchmarks.robustness import DEFAULT_THRESHOLD_CM, aggregate_study

        thr = DEFAULT_THRESHOLD_CM if self.threshold_cm is None else self.threshold_cm
        try:
            aggregate_study(sweep_dir, self.kind, thr, figures=self.figures)
        except Exception as exc:
            print(f"vmsctl: aggregation of {sweep_dir} failed ({type(exc).__name__}: {exc}); "
                  f"the job dirs are intact, rerun: python -m benchmarks.robustness "
                  f"{sweep_dir} --kind {self.kind}", file=sys.stderr, flush=True)
            raise


_BASIC_SWEEPER = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"


def expected_jobs(config: DictConfig) -> int | None:
    """How many jobs the multirun of ``config`` launches, where its sweeper is Hydra's basic
    one (the product of its swept values, as the sweeper expands them: its ``params`` and the
    command line's overrides); None for another sweeper or what cannot be parsed (e.g. a
    ``glob`` sweep). Only a hint: it tells the aggregation worker which job is the last."""
    try:
        sweeper = OmegaConf.select(config, "hydra.sweeper")
        if sweeper is None or sweeper.get("_target_") != _BASIC_SWEEPER:
            return None
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
        from hydra.core.override_parser.overrides_parser import OverridesParser

        params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
        task = list(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
        overrides = OverridesParser.create().parse_overrides(params + task)
        return sum(len(batch) for batch in BasicSweeper.split_arguments(overrides, None))
    except Exception:
        return None


# ---------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.aggregate", description=__doc__
                                .split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("dir", help="a sweep dir (multirun/...) or a single run's output dir")
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print the table")
    a = p.parse_args(argv)
    try:
        aggregate(a.dir, figures=not a.no_figures, quiet=a.quiet)
    except FileNotFoundError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
