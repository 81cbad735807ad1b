"""Aggregate a sweep into the paper's Table 2 and Figs. 1-2: ``python -m benchmarks.aggregate DIR``.

Reads every job dir under DIR (a dir holding ``.hydra/config.yaml``; its ``.hydra/overrides.yaml``
and ``metrics.json``, and ``timeseries.csv.gz`` for the figures) and writes into DIR:

- ``table2.csv``, ``table2.md``, ``table2.tex``: one row per job, grouped by the swept keys,
  with the paper's Table 2 row (``source=paper``, Section 6) after ours for each law; rows in the
  order standard, hydrodynamic, smc, csma (then any other law). Columns: ``source, controller,
  equation, model_error, disturbance``, every other override that changes the experiment
  (:func:`experiment_keys`: swept or the same in every job, e.g. ``scenario=short`` or
  ``scenario.tasks``, lists shown as ``a, b, c``), ``status``, the six Table 2
  metrics, ``energy_thrusters, energy_joints``, ``pos_rate`` (the steady-state decay rate of the
  ee position error, 1/s, :func:`vmsctl.sim.experiment.compute_metrics`; the gate's statistic of
  SMC), ``warnings`` (the kinds of the run's warnings,
  :func:`vmsctl.sim.diagnostics.warning_tags`; the lines themselves are listed under table2.md and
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
this at the end of a multirun, in the sweep's process. The figures are drawn by
:mod:`benchmarks.sweep.figures` (its public names are also read from this module).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from benchmarks.sweep.gain_verdicts import gain_set_label
from benchmarks.sweep.jobs import (  # noqa: F401 - the job-reading names, read from here too
    COVERED,
    EQUATIONS,
    LAW_ORDER,
    METRIC_COLUMNS,
    PAPER_TABLE2,
    TABLE_COLUMNS,
    FileCache,
    Job,
    display_value,
    dotted_get,
    equation_of,
    experiment_keys,
    law_rank,
    load_job,
    load_jobs,
    swept_keys,
    write_text,
)
from vmsctl.sim.diagnostics import warning_tags

if TYPE_CHECKING:  # pandas is imported where tables are built: every job imports this
    import pandas as pd  # module (the Hydra callback), and most never aggregate

__all__ = ["aggregate", "write_aggregate", "load_jobs", "load_job", "FileCache", "build_table",
           "AggregateCallback", "PAPER_TABLE2", "experiment_keys", "display_value",
           "warning_notes", "TABLE_COLUMNS", "METRIC_COLUMNS", "LAW_ORDER",
           "main"]  # the figures: benchmarks.sweep.figures (its public names are read here too)

# ---------------------------------------------------------------------------- the table
def build_table(jobs: list[Job], with_paper: bool = True,
                root: str | Path | None = None) -> pd.DataFrame:
    """Table 2: our rows (one per job) with the paper's row after each law's rows where the
    law ran the paper's experiment (the AIAUV, ``scenario=paper``); ``job`` is the job dir,
    relative to ``root`` if given."""
    extra = [k for k in experiment_keys(jobs) if k not in COVERED]
    columns = [*TABLE_COLUMNS[:5], *extra, *TABLE_COLUMNS[5:], "gain_set", "warnings", "job",
               "message"]
    ours = sorted(jobs, key=lambda j: (law_rank(j.controller), j.num))
    rows: list[dict] = []
    laws = []
    for j in ours:
        if j.controller not in laws:
            laws.append(j.controller)
    for law in laws:
        for j in (j for j in ours if j.controller == law):
            row = {
                "source": "vmsctl", "controller": law, "equation": equation_of(law),
                "model_error": dotted_get(j.config, "model_error.name", ""),
                "disturbance": dotted_get(j.config, "disturbance.name", ""),
                "status": j.metrics.get("status", "?"),
                "job": os.path.relpath(j.dir, root) if root is not None else str(j.dir),
                "message": j.metrics.get("message", "") or "",
                "warnings": warning_tags(j.metrics.get("warnings")),
                "gain_set": gain_set_label(j.config),  # "(infeasible)": its verdict record
            }
            for k in extra:
                row[k] = display_value(j.overrides.get(k, ""))
            for k in METRIC_COLUMNS:
                v = j.metrics.get(k)
                row[k] = float(v) if isinstance(v, int | float) else math.nan
            rows.append(row)
        if with_paper and law in PAPER_TABLE2 and any(
                _paper_plant(j) and _paper_scenario(j) for j in ours if j.controller == law):
            row = {"source": "paper", "controller": law, "equation": equation_of(law),
                   "model_error": "paper", "disturbance": "paper", "status": "reported",
                   "job": "", "message": "Dyrhaug et al. (2023), Table 2", "warnings": "",
                   "gain_set": "paper"}
            row.update({k: "" for k in extra})
            row.update(zip(METRIC_COLUMNS[:6], PAPER_TABLE2[law], strict=True))
            row.update(energy_thrusters=math.nan, energy_joints=math.nan, pos_rate=math.nan)
            rows.append(row)
    import pandas as pd

    return pd.DataFrame(rows, columns=columns)


def _paper_scenario(job: Job) -> bool:
    """True for a job of the paper's scenario (``scenario=paper``, 20 s): the paper's rows are
    shown only beside runs of its experiment, never beside ``scenario=short`` (7 s)."""
    name = dotted_get(job.config, "scenario.name", None) or job.overrides.get("scenario") or "paper"
    return str(name) == "paper"


def _paper_plant(job: Job) -> bool:
    """True for a job on the AIAUV (``plant.name`` aiauv or a variant ``aiauv_*``, or no plant
    name): the paper's rows describe the paper's vehicle, not the UVMS or the space plant."""
    name = str(dotted_get(job.config, "plant.name", "aiauv") or "aiauv")
    return name == "aiauv" or name.startswith("aiauv_")


def warning_notes(jobs: list[Job], root: Path | None = None) -> list[str]:
    """``- law (job): warning: ...`` per warning of each job (the notes under table2.md)."""
    out = []
    for j in sorted(jobs, key=lambda j: (law_rank(j.controller), j.num)):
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


#: the figure functions' public names, now in :mod:`benchmarks.sweep.figures` (still read here)
_FIGURE_NAMES = ("FIG1_PANELS", "FIGURE_FILES", "save_fig", "write_figures")


def __getattr__(name: str):
    if name in _FIGURE_NAMES:
        from benchmarks.sweep import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    read the job dirs through a :class:`FileCache`; ``parallel``, ``ahead``: accepted for
    earlier callers, no effect (:func:`benchmarks.figures.write_figures`)."""
    root = Path(directory)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory (expected a Hydra sweep dir)")
    jobs = load_jobs(root, cache)
    if not jobs:
        raise FileNotFoundError(f"{root}: no job dirs (no .hydra/config.yaml below it)")
    df = build_table(jobs, root=root)
    write_text(root / "table2.csv", df.to_csv(index=False))
    md = _markdown(df)
    notes = [f"- {r.controller} ({r.job}): {r.status}: {r.message}"
             for r in df.itertuples() if r.source == "vmsctl" and r.status != "ok"]
    notes += warning_notes(jobs, root)
    header = ("Steady-state end-effector pose error two-norms (position in cm, std in mm; "
              "orientation: vector part of the error quaternion) and energy proxies; "
              "`paper` rows: Dyrhaug et al. (2023), Table 2.\n\n")
    write_text(root / "table2.md", header + md + "\n" + ("\n" + "\n".join(notes) + "\n"
                                                          if notes else ""))
    write_text(root / "table2.tex", f"% generated by benchmarks.aggregate from {root}\n"
                + _latex(df) + "\n")
    if figures:
        from benchmarks.sweep.figures import write_figures

        write_figures(jobs, root, cache, parallel, ahead)
    from benchmarks.sweep.claims import after_sweep  # claims.{csv,md} (+ stats over seeds)

    lines = [md, *notes, f"wrote {root}/table2.{{csv,md,tex}}" +
             (", fig1.{png,pdf}, fig2.{png,pdf}, energy.png" if figures else ""),
             after_sweep(root, jobs, figures)]
    return df, "".join(line + "\n" for line in lines)


# ---------------------------------------------------------------------------- Hydra callback
class AggregateCallback(Callback):
    """Runs :func:`aggregate` on the sweep dir at the end of a multirun (``conf/config.yaml``:
    ``hydra.callbacks.aggregate``), in the sweep's process. ``figures=false`` skips the
    figures. At the end the sweep's failed jobs (and,
    with ``fail_on_diverged=true``, its diverged and lost runs) are named on stderr and make
    the process exit 1 (:mod:`benchmarks.sweep.exit_status`)."""

    def __init__(self, figures: bool = True, kind: str = "table2",
                 threshold_cm: float | None = None, fail_on_diverged: bool = False) -> None:
        self.figures = figures
        self.fail_on_diverged = bool(fail_on_diverged)  # benchmarks.sweep.exit_status
        self.kind = kind  # table2 | robustness | montecarlo (benchmarks.sweep.robustness)
        self.threshold_cm = threshold_cm

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        """The tables and figures, then the sweep's summary lines and exit status
        (:mod:`benchmarks.sweep.exit_status`)."""
        from benchmarks.sweep import exit_status as sweep_exit

        self._aggregate_sweep(config)
        sweep_exit.settle(Path(config.hydra.sweep.dir), self.fail_on_diverged)

    def _aggregate_sweep(self, config: DictConfig) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        if self.kind != "table2":
            self._study(sweep_dir)
            return
        try:
            aggregate(sweep_dir, figures=self.figures)
        except Exception as exc:
            print(f"vmsctl: aggregation of {sweep_dir} failed ({type(exc).__name__}: {exc}); "
                  f"the job dirs are intact, rerun: python -m benchmarks.aggregate {sweep_dir}",
                  file=sys.stderr, flush=True)
            raise

    def _study(self, sweep_dir: Path) -> None:
        """``experiment=robustness`` / ``montecarlo``: see :mod:`benchmarks.sweep.robustness`."""
        from benchmarks.sweep.robustness import DEFAULT_THRESHOLD_CM, aggregate_study

        thr = DEFAULT_THRESHOLD_CM if self.threshold_cm is None else self.threshold_cm
        try:
            aggregate_study(sweep_dir, self.kind, thr, figures=self.figures)
        except Exception as exc:
            print(f"vmsctl: aggregation of {sweep_dir} failed ({type(exc).__name__}: {exc}); "
                  f"the job dirs are intact, rerun: python -m benchmarks.robustness "
                  f"{sweep_dir} --kind {self.kind}", file=sys.stderr, flush=True)
            raise


def expected_jobs(config: DictConfig) -> int | None:
    """How many jobs the multirun of ``config`` launches, where its sweeper is Hydra's basic
    one: the product of the swept values' counts of its ``params`` and the command line's
    overrides (the command line wins for a key in both), parsed by Hydra's public override
    parser; None for another sweeper or what cannot be counted (e.g. a ``glob`` sweep). Only
    a hint (the sweep's progress lines)."""
    try:
        sweeper = OmegaConf.select(config, "hydra.sweeper")
        if sweeper is None or not str(sweeper.get("_target_", "")).endswith(".BasicSweeper"):
            return None
        from hydra.core.override_parser.overrides_parser import OverridesParser

        params = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()]
        task = list(OmegaConf.select(config, "hydra.overrides.task", default=[]) or [])
        by_key = {o.get_key_element(): o
                  for o in OverridesParser.create().parse_overrides(params + task)}
        n = 1
        for o in by_key.values():
            if o.is_sweep_override():
                n *= len(list(o.sweep_string_iterator()))
        return n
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
