"""Robustness maps, margins and Monte Carlo summaries: ``python -m benchmarks.robustness DIR``.

Reads the job dirs of a sweep (as :mod:`benchmarks.sweep.aggregate` does) and writes into DIR:

``--kind robustness`` (``experiment=robustness``: law x model-error magnitude x disturbance
magnitude):

- ``robustness.csv``, ``.md``, ``.tex``: one row per law and grid cell (and any other swept key,
  e.g. ``controller.sv_tol``): the steady-state end-effector position error, mean over the
  cell's runs of each run's mean (``pos_mean_cm``) and the max of their maxima
  (``pos_max_cm``), the same for the orientation, the diverged fraction and the mean energies;
- ``margins.csv``, ``.md``: per law, the *robustness margin*: the largest disturbance magnitude
  (and the largest model error) up to which every grid cell passes, i.e. is ``ok`` with
  ``pos_mean_cm`` below the threshold (``--threshold-cm``, default 3 cm: about twice the
  paper's worst Table 2 row, 1.56 cm); for SMC and CSMA beside it the disturbance at which the
  sliding condition K'_s >= |Jbar^+T f| of the proof (Theorem 8) first fails, per task, at the
  initial state (:func:`sliding_limits`);
- ``heatmap.png``, ``.pdf``: the mean position error over the grid, one panel per law, one
  shared logarithmic colour scale, diverged cells marked ``x``, failed cells hatched.

``--kind montecarlo`` (``experiment=montecarlo``: law x seed of ``model_error=random`` and
noise):

- ``montecarlo.csv``, ``.md``: per law over its seeds: runs, diverged, success rate (``ok`` and
  ``pos_mean_cm`` below the threshold), median, p90 and worst position error, median and worst
  orientation error, median energies; ``montecarlo_runs.csv`` lists every run;
- ``montecarlo.png``, ``.pdf``: box plots with every seed as a point, per law.

Magnitudes: the model error of a job is ``model_error.inertia_scale - 1`` (``kind=scale``: the
paper's single factor, 0.4 at the paper's point) or ``model_error.spread`` (``kind=random``);
its disturbance magnitude is ``max |disturbance.value|`` (the paper's f = 1).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from benchmarks.sweep.figures import save_fig
from benchmarks.sweep.jobs import Job, dotted_get, law_rank, load_jobs, swept_keys, write_text
from vmsctl.errors import ConfigError

__all__ = ["grid_frame", "cell_table", "margins", "sliding_limits", "montecarlo_summary",
           "aggregate_study", "STUDIES", "DEFAULT_THRESHOLD_CM", "main"]

STUDIES = ("robustness", "montecarlo")
DEFAULT_THRESHOLD_CM = 3.0
#: keys that are the grid's axes (or the replicate), not grouping columns
_AXES = ("controller", "controller.name", "model_error", "model_error.name",
         "model_error.inertia_scale", "model_error.coriolis_scale", "model_error.spread",
         "disturbance.value", "seed", "model_error.seed", "sensing.seed", "disturbance.seed")


# ---------------------------------------------------------------------------- per job
def _model_error(job: Job) -> float:
    me = dotted_get(job.config, "model_error", {}) or {}
    if me.get("kind", "scale") == "random":
        return float(me.get("spread", math.nan))
    return float(me.get("inertia_scale", 1.0)) - 1.0


def _disturbance(job: Job) -> float:
    d = dotted_get(job.config, "disturbance", {}) or {}
    if d.get("kind") == "none":
        return 0.0
    v = np.abs(np.asarray(d.get("value", 0.0), dtype=float))
    return float(v.max()) if v.size else 0.0


def _num(x) -> float:
    return float(x) if isinstance(x, int | float) and not isinstance(x, bool) else math.nan


def grid_frame(jobs: list[Job]) -> tuple[pd.DataFrame, list[str]]:
    """One row per job: law, ``model_error``, ``disturbance`` (magnitudes), the other swept
    keys, seed, status and metrics; and the list of those other keys."""
    extra = [k for k in swept_keys(jobs) if k not in _AXES]
    rows = []
    for j in jobs:
        m = j.metrics
        row = {"controller": j.controller, "model_error": round(_model_error(j), 9),
               "disturbance": round(_disturbance(j), 9)}
        for k in extra:
            row[k] = j.overrides.get(k, "")
        row.update(seed=dotted_get(j.config, "seed"), status=m.get("status", "?"),
                   pos_mean_cm=_num(m.get("pos_mean_cm")), pos_max_cm=_num(m.get("pos_max_cm")),
                   ori_mean=_num(m.get("ori_mean")), ori_max=_num(m.get("ori_max")),
                   energy_thrusters=_num(m.get("energy_thrusters")),
                   energy_joints=_num(m.get("energy_joints")),
                   wall_time=_num(m.get("wall_time")), job=j.dir.name)
        rows.append(row)
    df = pd.DataFrame(rows)
    if len(df):
        df = df.sort_values(by=["controller", "model_error", "disturbance", *extra],
                            key=lambda s: s.map(lambda v: law_rank(v)) if s.name ==
                            "controller" else s, kind="stable").reset_index(drop=True)
    return df, extra


def _passes(status: pd.Series, err: pd.Series, threshold: float) -> pd.Series:
    return (status == "ok") & (err < threshold)


# ---------------------------------------------------------------------------- the grid
def cell_table(df: pd.DataFrame, extra: list[str]) -> pd.DataFrame:
    """Per law, other swept keys and grid cell: runs, the diverged fraction, the mean of the
    runs' mean errors, the max of their max errors, mean energies (NaN where none finished)."""
    keys = ["controller", *extra, "model_error", "disturbance"]
    g = df.groupby(keys, sort=False, dropna=False)
    out = g.agg(runs=("status", "size"),
                diverged_fraction=("status", lambda s: float((s == "diverged").mean())),
                failed=("status", lambda s: int(s.isin(["failed", "missing"]).sum())),
                pos_mean_cm=("pos_mean_cm", "mean"), pos_max_cm=("pos_max_cm", "max"),
                ori_mean=("ori_mean", "mean"), ori_max=("ori_max", "max"),
                energy_thrusters=("energy_thrusters", "mean"),
                energy_joints=("energy_joints", "mean")).reset_index()
    return out


def _margin(axis_vals: np.ndarray, ok: np.ndarray) -> float:
    """The largest axis value up to which every cell passes (NaN: the smallest fails)."""
    order = np.argsort(axis_vals)
    best = math.nan
    for i in order:
        if not ok[i]:
            break
        best = float(axis_vals[i])
    return best


def margins(cells: pd.DataFrame, extra: list[str], threshold: float,
            paper_e: float = 0.4, paper_f: float = 1.0) -> pd.DataFrame:
    """Per law (and other swept keys): the disturbance margin at the grid's model error
    closest to ``paper_e`` and at the smallest one, and the model-error margin at the
    disturbance closest to ``paper_f`` and at the smallest one. A cell passes if none of its
    runs failed or diverged and its mean position error is below ``threshold`` (cm)."""
    rows = []
    cells = cells.copy()
    cells["pass"] = ((cells["diverged_fraction"] == 0) & (cells["failed"] == 0)
                     & (cells["pos_mean_cm"] < threshold))
    for key, grp in cells.groupby(["controller", *extra], sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        es = np.sort(grp["model_error"].unique())
        fs = np.sort(grp["disturbance"].unique())
        e_near = float(es[np.argmin(np.abs(es - paper_e))])
        f_near = float(fs[np.argmin(np.abs(fs - paper_f))])
        row = dict(zip(["controller", *extra], key, strict=True))
        for label, e in ((f"f_margin_at_e={e_near:g}", e_near), (f"f_margin_at_e={es[0]:g}",
                                                                  float(es[0]))):
            sub = grp[grp["model_error"] == e]
            row[label] = _margin(sub["disturbance"].to_numpy(), sub["pass"].to_numpy())
        for label, f in ((f"e_margin_at_f={f_near:g}", f_near), (f"e_margin_at_f={fs[0]:g}",
                                                                 float(fs[0]))):
            sub = grp[grp["disturbance"] == f]
            row[label] = _margin(sub["model_error"].to_numpy(), sub["pass"].to_numpy())
        row["cells_passed"] = f"{int(grp['pass'].sum())}/{len(grp)}"
        row["grid_max_f"] = float(fs[-1])
        row["grid_max_e"] = float(es[-1])
        rows.append(row)
    return pd.DataFrame(rows)


def sliding_limits(cfg) -> dict[str, float]:
    """The disturbance magnitude (times the unit f) at which the sliding condition of the
    proof, K'_s >= |(Jbar^+T f)_j| on every row j of a task (Theorem 8's condition for (14),
    element-wise as sgn acts), first fails, per task at the initial state: K'_s / max_j
    |(Jbar^+T f_1)_j| with f_1 the job's f scaled to magnitude 1. Uses the controller's own
    Jbar^+ (its M; the M-weighted inverse does not change with a single M-scale factor).
    Returns {task name: limit} (inf where that task's rows see no force)."""
    from vmsctl.sim.experiment import Experiment

    exp = Experiment(cfg)
    m, d = exp.model, exp.data
    import mujoco

    mujoco.mj_forward(m, d)
    _, dec, _ = exp.controller.law_inputs(d, 0.0)
    dc = exp.cfg.disturbance
    v = np.asarray(dc.value, dtype=float)
    scale = float(np.abs(v).max()) if v.size else 0.0
    f_unit = np.broadcast_to(v / scale if scale > 0 else np.ones(1), (exp.plant.nv,))
    q = exp.plant.paper_to_qfrc(d, np.array(f_unit, dtype=float))
    F = dec.Jbar_pinv.T @ q
    ks = np.diag(exp.controller.Ks)
    out = {}
    o = 0
    for task in exp.stack.tasks:
        sl = slice(o, o + task.dim)
        o += task.dim
        a = np.abs(F[sl])
        k = ks[sl]
        with np.errstate(divide="ignore"):
            lim = np.where(a > 0, k / np.where(a > 0, a, 1.0), np.inf)
        out[task.name] = float(lim.min())
        if task.dim == 6:  # a pose task: its position and orientation rows apart
            out[f"{task.name}.pos"], out[f"{task.name}.ori"] = float(lim[:3].min()), \
                float(lim[3:].min())
    return out


def _drop_none(d):
    return {k: _drop_none(v) if isinstance(v, dict) else v for k, v in d.items()
            if v is not None}


def _sliding_columns(jobs: list[Job], mg: pd.DataFrame) -> pd.DataFrame:
    """Add ``sliding_f_<task>`` (the ee tasks and the base) for SMC/CSMA rows of ``mg``."""
    seen: dict[str, dict] = {}
    for j in jobs:
        law = j.controller
        if law in seen or law not in ("smc", "csma"):
            continue
        # metrics.json writes non-finite numbers (e.g. an infinite bound) as null: leave those
        # keys to the schema's defaults
        cfg = _drop_none({k: v for k, v in j.config.items() if k not in ("hydra", "resume")})
        try:
            lim = sliding_limits(cfg)
        except Exception as exc:  # the margins stand without the prediction
            print(f"vmsctl: sliding condition for {law} not computed ({exc})", file=sys.stderr)
            continue
        seen[law] = lim
    mg = mg.copy()
    for law, lim in seen.items():
        for task in ("ee_pose.pos", "ee_pose.ori", "base_pose"):
            if task in lim:
                col = "sliding_f_" + task.replace("_pose.", "_")
                mg.loc[mg["controller"] == law, col] = lim[task]
    return mg


def _fmt_frame(df: pd.DataFrame, missing=lambda col: "nan") -> pd.DataFrame:
    """Floats as text (4 significant digits); a NaN as ``missing(column)``."""
    out = df.copy()
    for c in out.columns:
        if out[c].dtype.kind == "f":
            out[c] = [(missing(c) if not math.isfinite(v) else f"{v:.4g}") for v in out[c]]
    return out.astype(str)


def _margin_text(col: str) -> str:
    """What a NaN of margins.csv means in margins.md: ``-`` where a law has no sliding term
    (``sliding_f_*``), ``none`` for a margin (even the grid's smallest value fails)."""
    return "-" if col.startswith("sliding_f_") else "none"


def _md(df: pd.DataFrame, missing=lambda col: "nan") -> str:
    from tabulate import tabulate

    return tabulate(_fmt_frame(df, missing), headers="keys", tablefmt="github",
                    showindex=False, disable_numparse=True)


def _tex(df: pd.DataFrame) -> str:
    from tabulate import tabulate

    return tabulate(_fmt_frame(df), headers="keys", tablefmt="latex_booktabs",
                    showindex=False, disable_numparse=True)


def write_heatmap(cells: pd.DataFrame, extra: list[str], out: Path, threshold: float) -> None:
    """heatmap.png/.pdf: mean position error over (disturbance x model error), one panel per
    law (and other swept-key value), shared log colour scale; x diverged, hatched failed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    panels = list(cells.groupby(["controller", *extra], sort=False, dropna=False))
    vals = cells["pos_mean_cm"].to_numpy(dtype=float)
    fin = vals[np.isfinite(vals) & (vals > 0)]
    lo, hi = (float(fin.min()), float(fin.max())) if len(fin) else (1e-2, 1.0)
    hi = max(hi, lo * 1.01)
    norm = LogNorm(vmin=lo, vmax=hi)
    ncol = min(4, len(panels))
    nrow = math.ceil(len(panels) / ncol)
    # constrained layout: the title, the panels' titles and the colour bar never overlap
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 3.1 * nrow), squeeze=False,
                             layout="constrained")
    im = None
    for ax, (key, grp) in zip(axes.flat, panels, strict=False):
        key = key if isinstance(key, tuple) else (key,)
        fs = np.sort(grp["disturbance"].unique())
        es = np.sort(grp["model_error"].unique())
        Z = np.full((len(es), len(fs)), np.nan)
        for r in grp.itertuples():
            i, k = int(np.searchsorted(es, r.model_error)), int(np.searchsorted(fs, r.disturbance))
            Z[i, k] = r.pos_mean_cm
            if r.diverged_fraction > 0:
                ax.text(k, i, "x", ha="center", va="center", color="k", fontsize=12)
            elif r.failed:
                ax.add_patch(plt.Rectangle((k - 0.5, i - 0.5), 1, 1, fill=False, hatch="//"))
            elif math.isfinite(r.pos_mean_cm):
                ax.text(k, i, f"{r.pos_mean_cm:.2g}", ha="center", va="center", fontsize=7,
                        color="w" if r.pos_mean_cm >= threshold else "k")
        im = ax.imshow(np.where(Z > 0, Z, np.nan), origin="lower", norm=norm, cmap="viridis",
                       aspect="auto")
        ax.set_xticks(range(len(fs)), [f"{v:g}" for v in fs])
        ax.set_yticks(range(len(es)), [f"{v:g}" for v in es])
        ax.set_xlabel("disturbance |f| (x paper's f)")
        if ax in axes[:, 0]:
            ax.set_ylabel("model error e (M, C x (1 + e))")
        ax.set_title(", ".join(str(k) for k in key), fontsize=9)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    if im is not None:
        cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.9)
        cb.set_label("mean ee position error (cm), steady state")
    fig.suptitle(f"Robustness map (x: diverged; numbers in white: >= {threshold:g} cm)")
    for ext in ("png", "pdf"):
        save_fig(fig, out / f"heatmap.{ext}")
    plt.close(fig)


# ---------------------------------------------------------------------------- Monte Carlo
def montecarlo_summary(df: pd.DataFrame, extra: list[str], threshold: float) -> pd.DataFrame:
    """Per law over its seeds: runs, diverged, success rate, median / p90 / worst errors."""
    rows = []
    for key, g in df.groupby(["controller", *extra], sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        p = g["pos_mean_cm"].to_numpy(dtype=float)
        o = g["ori_mean"].to_numpy(dtype=float)
        ok = _passes(g["status"], g["pos_mean_cm"], threshold).to_numpy()
        # a run that did not finish counts as worst (inf) in the quantiles
        pw = np.where((g["status"] == "ok").to_numpy() & np.isfinite(p), p, np.inf)
        ow = np.where((g["status"] == "ok").to_numpy() & np.isfinite(o), o, np.inf)
        row = dict(zip(["controller", *extra], key, strict=True))
        row.update(runs=len(g), diverged=int((g["status"] == "diverged").sum()),
                   failed=int(g["status"].isin(["failed", "missing"]).sum()),
                   success_rate=float(ok.mean()),
                   pos_median_cm=float(np.quantile(pw, 0.5, method="inverted_cdf")),
                   pos_p90_cm=float(np.quantile(pw, 0.9, method="inverted_cdf")),
                   pos_worst_cm=float(pw.max()),
                   ori_median=float(np.quantile(ow, 0.5, method="inverted_cdf")),
                   ori_worst=float(ow.max()),
                   energy_thrusters_median=float(np.nanmedian(g["energy_thrusters"])),
                   energy_joints_median=float(np.nanmedian(g["energy_joints"])),
                   seeds=f"{g['seed'].min()}..{g['seed'].max()}")
        rows.append(row)
    return pd.DataFrame(rows)


def write_montecarlo_plot(df: pd.DataFrame, extra: list[str], out: Path,
                          threshold: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(df.groupby(["controller", *extra], sort=False, dropna=False))
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, col, lab in ((axes[0], "pos_mean_cm", "mean ee position error (cm)"),
                         (axes[1], "ori_mean", "mean ee orientation error")):
        data, names = [], []
        for i, (key, g) in enumerate(groups):
            key = key if isinstance(key, tuple) else (key,)
            okv = g.loc[g["status"] == "ok", col].to_numpy(dtype=float)
            okv = okv[np.isfinite(okv) & (okv > 0)]
            data.append(okv if len(okv) else np.array([np.nan]))
            bad = int((g["status"] != "ok").sum())
            names.append(", ".join(str(k) for k in key) + (f"\n({bad} not ok)" if bad else ""))
            ax.plot(np.full(len(okv), i + 1) + np.linspace(-0.15, 0.15, len(okv)), okv, ".",
                    color="k", alpha=0.5, markersize=4)
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(names) + 1), names, fontsize=8)
        if any(np.isfinite(x).any() for x in data):  # every run failed: no log axis to draw
            ax.set_yscale("log")
        ax.set_ylabel(lab)
        ax.grid(True, axis="y", alpha=0.3)
        if col == "pos_mean_cm":
            ax.axhline(threshold, color="C3", linestyle=":", linewidth=1)
    n = int(df.groupby("controller").size().max()) if len(df) else 0
    fig.suptitle(f"Monte Carlo over {n} seeds per law (model_error=random + noise)")
    fig.tight_layout()
    for ext in ("png", "pdf"):
        save_fig(fig, out / f"montecarlo.{ext}")
    plt.close(fig)


# ---------------------------------------------------------------------------- entry points
def aggregate_study(directory: str | Path, kind: str = "robustness",
                    threshold_cm: float = DEFAULT_THRESHOLD_CM, figures: bool = True,
                    quiet: bool = False, sliding: bool = True) -> dict[str, pd.DataFrame]:
    """Write the study's files into ``directory`` (module docstring); return its tables.
    Raises ConfigError on a bad kind or threshold, or a grid without cells."""
    if kind not in STUDIES:
        raise ConfigError("kind", kind, f"one of {list(STUDIES)}")
    if not (isinstance(threshold_cm, int | float) and math.isfinite(threshold_cm)
            and threshold_cm > 0):
        raise ConfigError("threshold_cm", threshold_cm, "a positive error threshold (cm)")
    root = Path(directory)
    if not root.is_dir():
        raise ConfigError("dir", str(root), "an existing sweep dir")
    jobs = load_jobs(root)
    df, extra = grid_frame(jobs)
    if df.empty:
        raise ConfigError("dir", str(root), f"a sweep dir with job dirs: the {kind} grid has "
                          "no cells (no .hydra/config.yaml below it)")
    out: dict[str, pd.DataFrame] = {}
    if kind == "robustness":
        cells = cell_table(df, extra)
        mg = margins(cells, extra, threshold_cm)
        if sliding:
            mg = _sliding_columns(jobs, mg)
        write_text(root / "robustness.csv", cells.to_csv(index=False))
        head = (f"Steady-state end-effector errors per law and grid cell (model error e: M, C "
                f"x (1 + e) or random spread; disturbance: |f| in units of the paper's f); "
                f"{len(df)} runs.\n\n")
        write_text(root / "robustness.md", head + _md(cells) + "\n")
        write_text(root / "robustness.tex", f"% generated by benchmarks.robustness from "
                    f"{root}\n" + _tex(cells) + "\n")
        write_text(root / "margins.csv", mg.to_csv(index=False))
        mhead = (f"Robustness margins: the largest grid value up to which every cell is ok "
                 f"with mean ee position error < {threshold_cm:g} cm (none: the smallest "
                 f"fails). sliding_f_<task>: |f| at which K'_s >= |Jbar^+T f| first fails on "
                 f"that task's rows (initial state; ee_pos / ee_ori: the ee pose task's "
                 f"position / orientation rows; -: a law without a sliding term).\n\n")
        write_text(root / "margins.md", mhead + _md(mg, _margin_text) + "\n")
        if figures:
            write_heatmap(cells, extra, root, threshold_cm)
        out.update(cells=cells, margins=mg)
        shown = mg
    else:
        summ = montecarlo_summary(df, extra, threshold_cm)
        write_text(root / "montecarlo_runs.csv", df.to_csv(index=False))
        write_text(root / "montecarlo.csv", summ.to_csv(index=False))
        head = (f"Monte Carlo per law: success = ok and mean ee position error < "
                f"{threshold_cm:g} cm; quantiles count runs that did not finish as worst.\n\n")
        write_text(root / "montecarlo.md", head + _md(summ) + "\n")
        if figures:
            write_montecarlo_plot(df, extra, root, threshold_cm)
        out.update(runs=df, summary=summ)
        shown = summ
    from benchmarks.sweep.claims import after_study  # stats over seeds (+ claims: Monte Carlo)

    line = after_study(root, kind, figures, jobs)
    if not quiet:
        print(_md(shown, _margin_text) if kind == "robustness" else _md(shown))
        if line:
            print(line)
        print(f"wrote {root}/" + ("robustness.{csv,md,tex}, margins.{csv,md}, heatmap.{png,pdf}"
                                  if kind == "robustness" else
                                  "montecarlo.{csv,md}, montecarlo_runs.csv, "
                                  "montecarlo.{png,pdf}"))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.robustness",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep dir of experiment=robustness or experiment=montecarlo")
    p.add_argument("--kind", default="robustness", help="robustness | montecarlo")
    p.add_argument("--threshold-cm", type=float, default=DEFAULT_THRESHOLD_CM,
                   help="pass/success threshold on the mean ee position error (cm)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-sliding", action="store_true", help="skip the sliding-condition columns")
    p.add_argument("-q", "--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        aggregate_study(a.dir, a.kind, a.threshold_cm, figures=not a.no_figures, quiet=a.quiet,
                        sliding=not a.no_sliding)
    except ConfigError as exc:
        print(f"vmsctl: error: ConfigError: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
