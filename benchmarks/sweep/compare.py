"""The baselines comparison (``experiment=baselines``): ``python -m benchmarks.compare DIR``.

Reads a sweep's job dirs (:func:`benchmarks.sweep.aggregate.load_jobs`) and writes into DIR:

- ``baselines.csv``, ``baselines.md``, ``baselines.tex``: one row per job, the laws of Table 1
  first, then the baselines (docs/baselines.md). Columns: Table 2's six steady-state end-effector
  metrics; the per-task RMS of the error two-norms over the steady state (end-effector and
  base position (cm) and orientation, from the recorded time series, every
  ``sim.record_every`` steps); the input total variation sum_k sum_a |u_a[k+1] - u_a[k]| of
  thrusters (N) and joints (N m) over the run; time in saturation (fraction of recorded
  samples with any actuator at its limit) and the fraction of thruster samples at a limit;
  the energy proxy sum_k u[k]^2 dt (thrusters, joints); and the wall time per controller
  evaluation (us; the machine's load included, see ``benchmarks.perf.measure`` for speed).
- ``error_energy.png``/``.pdf``: steady-state mean end-effector position error vs thruster
  energy, one point per law.

A Hydra callback (:class:`CompareCallback`, set in ``conf/experiment/baselines.yaml``) runs
this at the end of the sweep, after the Table 2 aggregation.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from benchmarks.sweep.jobs import LAW_ORDER, Job, equation_of, load_jobs

__all__ = ["compare", "build_comparison", "CompareCallback", "COMPARE_COLUMNS", "main"]

#: the comparison's metric columns (after ``controller, equation, status``)
COMPARE_COLUMNS = (
    "pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max", "ori_std",
    "rms_ee_pos_cm", "rms_ee_ori", "rms_base_pos_cm", "rms_base_ori",
    "tv_thrusters", "tv_joints", "time_saturated", "sat_frac_thrusters",
    "energy_thrusters", "energy_joints", "eval_us",
)
_FORMATS = {c: ".3g" for c in COMPARE_COLUMNS}
_FORMATS.update(pos_mean_cm=".3f", pos_max_cm=".3f", pos_std_mm=".3f", ori_mean=".2e",
                ori_max=".2e", ori_std=".2e", rms_ee_ori=".2e", rms_base_ori=".2e",
                time_saturated=".3f", sat_frac_thrusters=".4f", eval_us=".0f")


def _tabulate_frame(df: pd.DataFrame, formats: dict, fmt: str) -> str:
    from tabulate import tabulate

    shown = df.copy()
    for col, spec in formats.items():
        if col in shown:
            shown[col] = [format(v, spec) if math.isfinite(v) else "nan" for v in df[col]]
    align = ["right" if c in formats else "left" for c in shown.columns]
    return tabulate(shown.astype(str), headers="keys", tablefmt=fmt, showindex=False,
                    disable_numparse=True, colalign=align)


def _order(name: str) -> tuple[int, str]:
    """Table 1's laws, then the baselines in BASELINE_LAWS order, then any other law."""
    from vmsctl.control.laws.baselines import BASELINE_LAWS

    known = (*LAW_ORDER, *BASELINE_LAWS)
    return (known.index(name), "") if name in known else (len(known), name)


def _num(v) -> float:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def _rms_columns(job: Job) -> dict[str, float]:
    """Per-task steady-state RMS and time in saturation from the job's time series."""
    out = {k: math.nan for k in ("rms_ee_pos_cm", "rms_ee_ori", "rms_base_pos_cm",
                                 "rms_base_ori", "time_saturated")}
    f = job.dir / "timeseries.csv.gz"
    if not f.is_file():
        return out
    ts = pd.read_csv(f)
    transient = float(job.config.get("scenario", {}).get("transient", 0.0))
    ss = ts[ts.t >= transient - 1e-12]
    if len(ss) == 0:
        return out
    for col, key, scale in (("ee_pos_err", "rms_ee_pos_cm", 100.0), ("ee_ori_err", "rms_ee_ori",
                            1.0), ("base_pos_err", "rms_base_pos_cm", 100.0),
                            ("base_ori_err", "rms_base_ori", 1.0)):
        if col in ss:
            out[key] = float(np.sqrt(np.mean(ss[col].to_numpy() ** 2)) * scale)
    if "n_saturated" in ts:
        out["time_saturated"] = float(np.mean(ts["n_saturated"].to_numpy() > 0))
    return out


def build_comparison(jobs: list[Job]) -> pd.DataFrame:
    rows = []
    for j in sorted(jobs, key=lambda j: (_order(j.controller), j.num)):
        m = j.metrics
        row = {"controller": j.controller, "equation": equation_of(j.controller),
               "status": m.get("status", "missing")}
        for k in COMPARE_COLUMNS[:6]:
            row[k] = _num(m.get(k))
        row.update(_rms_columns(j))
        row["tv_thrusters"] = _num(m.get("total_variation_thrusters"))
        row["tv_joints"] = _num(m.get("total_variation_joints"))
        row["sat_frac_thrusters"] = _num(m.get("saturated_fraction_thrusters"))
        row["energy_thrusters"] = _num(m.get("energy_thrusters"))
        row["energy_joints"] = _num(m.get("energy_joints"))
        ev = _num(m.get("controller_evaluations"))
        row["eval_us"] = _num(m.get("wall_time")) / ev * 1e6 if ev and ev > 0 else math.nan
        row["job"] = j.dir.name
        rows.append(row)
    return pd.DataFrame(rows, columns=["controller", "equation", "status", *COMPARE_COLUMNS,
                                       "job"])


def _figure(df: pd.DataFrame, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = df[np.isfinite(df.pos_mean_cm) & np.isfinite(df.energy_thrusters)]
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for i, r in enumerate(ok.itertuples()):
        paper = r.controller in ("standard", "hydrodynamic", "smc", "csma")
        ax.scatter(r.energy_thrusters, r.pos_mean_cm, s=50, marker="o" if paper else "s",
                   color=f"C{i % 10}", label=f"{r.controller} {r.equation}".strip())
        ax.annotate(r.controller, (r.energy_thrusters, r.pos_mean_cm), textcoords="offset points",
                    xytext=(5, 4), fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("thruster energy proxy  sum u^2 dt  [N^2 s]")
    ax.set_ylabel("steady-state mean EE position error [cm]")
    ax.set_title("error vs input energy (circles: Table 1 laws, squares: baselines)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        fig.savefig(out / f"error_energy.{ext}", dpi=130)
    plt.close(fig)


def compare(directory: str | Path, figures: bool = True, quiet: bool = False) -> pd.DataFrame:
    """Write baselines.{csv,md,tex} (and error_energy.{png,pdf}) in ``directory``."""
    from benchmarks.sweep.jobs import write_text as write_atomic

    root = Path(directory)
    jobs = load_jobs(root)
    if not jobs:
        raise FileNotFoundError(f"{root}: no job dirs (no .hydra/config.yaml below it)")
    df = build_comparison(jobs)
    write_atomic(root / "baselines.csv", df.to_csv(index=False))
    shown = df.drop(columns=["job"])
    md = _tabulate_frame(shown, _FORMATS, "github")
    header = ("Table 2's steady-state end-effector metrics, per-task steady-state RMS (cm, "
              "rad-like), input total variation (N, N m), time in saturation, energy proxies "
              "(N^2 s, N^2 m^2 s) and wall time per controller evaluation (us).\n\n")
    write_atomic(root / "baselines.md", header + md + "\n")
    write_atomic(root / "baselines.tex", f"% generated by benchmarks.compare from {root}\n"
                 + _tabulate_frame(shown, _FORMATS, "latex_booktabs") + "\n")
    if figures:
        _figure(df, root)
    if not quiet:
        print(md)
        print(f"wrote {root}/baselines.{{csv,md,tex}}" + (", error_energy.{png,pdf}"
                                                          if figures else ""))
    return df


class CompareCallback(Callback):
    """Runs :func:`compare` on the sweep dir at the end of a multirun."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(config.hydra.sweep.dir)
        try:
            compare(sweep_dir)
        except Exception as exc:
            print(f"vmsctl: comparison of {sweep_dir} failed ({type(exc).__name__}: {exc}); "
                  f"rerun: python -m benchmarks.compare {sweep_dir}", file=sys.stderr,
                  flush=True)
            raise


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.compare",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep dir of experiment=baselines")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        compare(a.dir, figures=not a.no_figures, quiet=a.quiet)
    except FileNotFoundError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
