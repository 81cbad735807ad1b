"""Statistics over seeds: ``python -m benchmarks.stats DIR``.

A comparison of laws over a distribution of runs (a Monte Carlo study, robustness cells with
repeats, a sweep with ``seed=range(0,N)``) needs intervals and paired tests, not two means side
by side. Reads the job dirs of a sweep (:func:`benchmarks.sweep.aggregate.load_jobs`) and writes
into
DIR:

- ``stats.csv``, ``stats.md``: per law (and per value of any other swept key, e.g. a robustness
  cell) and metric: ``n`` (runs with a finite value), ``not_ok`` (runs whose status is not
  ``ok``: their metrics are left out, so they are counted here), ``mean``, ``median`` and the
  95 % bootstrap confidence interval of the mean (``ci_low``, ``ci_high``;
  :func:`scipy.stats.bootstrap`, percentile method, 9999 resamples, ``random_state=0``: the
  same files for the same runs). Efron & Tibshirani (1993), *An Introduction to the
  Bootstrap*, ch. 13.
- ``pairwise.csv``, ``pairwise.md``: per metric, every pair of laws paired by seed (only
  seeds where both have a finite value): the Wilcoxon signed-rank ``statistic`` and two-sided
  ``p`` (:func:`scipy.stats.wilcoxon`; Wilcoxon 1945), ``p_holm``: Holm's step-down
  correction across the pairs of that metric (Holm 1979, :func:`holm`), and ``effect``: the
  median over the seeds of the paired ratio ``law_a / law_b`` (below 1: law_a smaller).
- ``stats.png`` / ``.pdf``: the distributions, one box per law with every run as a point, one
  panel per metric of :data:`FIGURE_METRICS`; a logarithmic axis where a panel's values span
  more than a decade.

Written at the end of ``experiment=montecarlo``
(:class:`benchmarks.sweep.aggregate.AggregateCallback`)
and of any table-2-like sweep with more than one seed per law (:mod:`benchmarks.sweep.claims`).
"""

from __future__ import annotations

import argparse
import io
import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["METRICS", "FIGURE_METRICS", "STATS_COLUMNS", "PAIRWISE_COLUMNS", "holm",
           "bootstrap_ci", "runs_frame", "group_keys", "describe", "pairwise", "write_stats",
           "several_seeds", "main"]

#: the metrics summarised by default (metrics.json keys; benchmarks.run, vmsctl.sim.recorder)
METRICS = ("pos_mean_cm", "pos_max_cm", "ori_mean", "ori_max", "energy_thrusters",
           "energy_joints", "total_variation_thrusters", "total_variation_joints")
FIGURE_METRICS = ("pos_mean_cm", "ori_mean", "energy_thrusters", "energy_joints")
STATS_COLUMNS = ("law", "metric", "n", "not_ok", "mean", "median", "ci_low", "ci_high")
PAIRWISE_COLUMNS = ("law_a", "law_b", "metric", "n", "statistic", "p", "p_holm", "effect")
#: swept keys that are the replicate (the pairing key), not a grouping key
SEED_KEYS = ("seed", "model_error.seed", "sensing.seed", "disturbance.seed")
_LAW_KEYS = ("controller", "controller.name")
CONFIDENCE = 0.95
N_RESAMPLES = 9999
RANDOM_STATE = 0


# ---------------------------------------------------------------------------- the pieces
def holm(p) -> np.ndarray:
    """Holm's (1979) step-down adjusted p-values of the family ``p``: sort ascending,
    p_(i) x (m - i + 1) (i = 1..m), running maximum, capped at 1, back in the input order.
    NaN entries are left out of the family (and stay NaN)."""
    p = np.asarray(p, dtype=float)
    out = np.full(p.shape, math.nan)
    idx = np.flatnonzero(np.isfinite(p))
    m = len(idx)
    if m == 0:
        return out
    order = idx[np.argsort(p[idx], kind="stable")]
    adj = np.maximum.accumulate(p[order] * (m - np.arange(m)))
    out[order] = np.minimum(adj, 1.0)
    return out


def bootstrap_ci(x, statistic=np.mean, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The percentile bootstrap interval of ``statistic`` over the sample ``x`` (finite
    values only; :func:`scipy.stats.bootstrap`, :data:`N_RESAMPLES` resamples, fixed
    :data:`RANDOM_STATE`); (NaN, NaN) with fewer than two values. A sample of identical values
    gives the degenerate interval (x, x)."""
    from scipy.stats import bootstrap

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return math.nan, math.nan
    if np.all(x == x[0]):
        return float(x[0]), float(x[0])
    res = bootstrap((x,), statistic, confidence_level=confidence, n_resamples=N_RESAMPLES,
                    method="percentile", random_state=RANDOM_STATE, vectorized=True)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _number(v) -> float:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def _dotted(d: dict, dotted: str, default=None):
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return default
        d = d[part]
    return d


def runs_frame(jobs) -> pd.DataFrame:
    """One row per job (:class:`benchmarks.sweep.aggregate.Job`): ``law``, ``plant``, ``seed``,
    ``status``, ``job``, every swept override key (its value as a string) and every numeric
    metric of its metrics.json (NaN where a metric is missing or the run is not ``ok``)."""
    from benchmarks.sweep.jobs import swept_keys

    keys = [k for k in swept_keys(jobs) if k not in _LAW_KEYS]
    rows = []
    for j in jobs:
        m = j.metrics
        ok = m.get("status") == "ok"
        row = {"law": j.controller, "plant": _dotted(j.config, "plant.name", "aiauv"),
               "seed": _dotted(j.config, "seed"), "status": m.get("status", "?"),
               "job": str(j.dir)}
        row.update({k: j.overrides.get(k, "") for k in keys})
        for k, v in m.items():
            if isinstance(v, int | float) and not isinstance(v, bool) and k not in row:
                row[k] = float(v) if ok else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def group_keys(frame: pd.DataFrame, jobs=None) -> list[str]:
    """The columns of ``frame`` (from :func:`runs_frame`) that group the runs besides the law:
    the swept override keys other than the seed keys (:data:`SEED_KEYS`)."""
    from benchmarks.sweep.jobs import swept_keys

    swept = swept_keys(jobs) if jobs is not None else []
    return [k for k in swept if k in frame.columns and k not in _LAW_KEYS
            and k not in SEED_KEYS]


def several_seeds(frame: pd.DataFrame, by: list[str]) -> bool:
    """True where some law (within a group of ``by``) has runs at more than one seed."""
    if frame.empty or "seed" not in frame:
        return False
    return bool((frame.groupby(["law", *by], dropna=False)["seed"].nunique() > 1).any())


def _present(frame: pd.DataFrame, metrics) -> list[str]:
    return [m for m in metrics if m in frame.columns]


def _groups(frame: pd.DataFrame, by: list[str]):
    if not by:
        yield {}, frame
        return
    for key, g in frame.groupby(by, sort=False, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        yield dict(zip(by, key, strict=True)), g


def describe(frame: pd.DataFrame, by: list[str] | None = None,
             metrics=METRICS) -> pd.DataFrame:
    """:data:`STATS_COLUMNS` (after the ``by`` columns) per group, law and metric."""
    by = list(by or [])
    rows = []
    for gkey, g in _groups(frame, by):
        for law, lg in g.groupby("law", sort=False):
            not_ok = int((lg["status"] != "ok").sum())
            for metric in _present(lg, metrics):
                x = lg[metric].to_numpy(dtype=float)
                x = x[np.isfinite(x)]
                lo, hi = bootstrap_ci(x)
                rows.append({**gkey, "law": law, "metric": metric, "n": len(x),
                             "not_ok": not_ok,
                             "mean": float(x.mean()) if len(x) else math.nan,
                             "median": float(np.median(x)) if len(x) else math.nan,
                             "ci_low": lo, "ci_high": hi})
    return pd.DataFrame(rows, columns=[*by, *STATS_COLUMNS])


def paired(frame: pd.DataFrame, law_a: str, law_b: str, metric: str) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """The values of ``metric`` of two laws paired by seed (seeds where both are finite, in
    seed order)."""
    def by_seed(law: str) -> dict:
        sub = frame[frame["law"] == law]
        return {s: v for s, v in zip(sub["seed"].tolist(), sub[metric].to_numpy(dtype=float),
                                     strict=True) if math.isfinite(v)}

    a, b = by_seed(law_a), by_seed(law_b)
    seeds = sorted((s for s in a if s in b), key=str)
    return (np.array([a[s] for s in seeds], dtype=float),
            np.array([b[s] for s in seeds], dtype=float))


def _wilcoxon(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Two-sided Wilcoxon signed-rank test of a - b (NaN, NaN where it is undefined: fewer
    than two pairs or every difference zero)."""
    from scipy.stats import wilcoxon

    d = a - b
    if len(d) < 2 or np.all(d == 0):
        return math.nan, math.nan
    res = wilcoxon(a, b)
    return float(res.statistic), float(res.pvalue)


def _median_ratio(a: np.ndarray, b: np.ndarray) -> float:
    with np.errstate(divide="ignore", invalid="ignore"):
        r = a / b
    r = r[np.isfinite(r)]
    return float(np.median(r)) if len(r) else math.nan


def pairwise(frame: pd.DataFrame, by: list[str] | None = None,
             metrics=METRICS) -> pd.DataFrame:
    """:data:`PAIRWISE_COLUMNS` (after the ``by`` columns): each pair of laws (in their order
    of appearance) per group and metric, paired by seed; ``p_holm`` corrects across the pairs
    of one group and metric."""
    by = list(by or [])
    rows = []
    for gkey, g in _groups(frame, by):
        laws = list(dict.fromkeys(g["law"]))
        for metric in _present(g, metrics):
            family = []
            for law_a, law_b in itertools.combinations(laws, 2):
                a, b = paired(g, law_a, law_b, metric)
                stat, p = _wilcoxon(a, b)
                family.append({**gkey, "law_a": law_a, "law_b": law_b, "metric": metric,
                               "n": len(a), "statistic": stat, "p": p,
                               "effect": _median_ratio(a, b)})
            adj = holm([r["p"] for r in family])
            for r, ph in zip(family, adj, strict=True):
                r["p_holm"] = float(ph)
            rows += family
    return pd.DataFrame(rows, columns=[*by, *PAIRWISE_COLUMNS])


# ---------------------------------------------------------------------------- files
def _markdown(df: pd.DataFrame) -> str:
    from tabulate import tabulate

    shown = df.copy()
    for c in shown.columns:
        if shown[c].dtype.kind == "f":
            shown[c] = [("nan" if not math.isfinite(v) else f"{v:.4g}") for v in shown[c]]
    return tabulate(shown.astype(str), headers="keys", tablefmt="github", showindex=False,
                    disable_numparse=True)


def write_figure(frame: pd.DataFrame, out: Path, by: list[str],
                 metrics=FIGURE_METRICS) -> list[Path]:
    """``stats.png`` / ``.pdf``: a box per law (and group) per metric, every run a point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vmsctl.jobs.jobfiles import write_atomic

    metrics = _present(frame, metrics)
    if not metrics:
        return []
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.6 * len(metrics), 3.8), squeeze=False)
    cols = ["law", *by]
    for ax, metric in zip(axes[0], metrics, strict=True):
        data, names = [], []
        for key, g in frame.groupby(cols, sort=False, dropna=False):
            key = key if isinstance(key, tuple) else (key,)
            x = g[metric].to_numpy(dtype=float)
            data.append(x[np.isfinite(x)])
            names.append(", ".join(str(k) for k in key))
        for i, x in enumerate(data):
            ax.plot(np.full(len(x), i + 1) + np.linspace(-0.15, 0.15, len(x)), x, ".",
                    color="k", alpha=0.5, markersize=4)
        ax.boxplot([x if len(x) else np.array([np.nan]) for x in data], showfliers=False)
        ax.set_xticks(range(1, len(names) + 1), names, fontsize=7, rotation=30)
        pos = np.concatenate([x[x > 0] for x in data]) if data else np.array([])
        if len(pos) and pos.max() / pos.min() > 10:  # spans more than a decade
            ax.set_yscale("log")
        ax.set_title(metric, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    n = int(frame.groupby(cols, dropna=False).size().max())
    fig.suptitle(f"Distributions over seeds (up to {n} runs per box)")
    fig.tight_layout()
    paths = [out / f"stats.{ext}" for ext in ("png", "pdf")]
    for p in paths:
        buf = io.BytesIO()
        fig.savefig(buf, format=p.suffix.lstrip("."), dpi=150, bbox_inches="tight")
        write_atomic(p, buf.getvalue())
    plt.close(fig)
    return paths


def write_stats(directory: str | Path, figures: bool = True, quiet: bool = True,
                metrics=METRICS, jobs=None) -> dict[str, pd.DataFrame]:
    """Write stats.{csv,md}, pairwise.{csv,md} (and stats.{png,pdf}) into ``directory`` from
    its job dirs (or ``jobs`` already read); return the two tables. FileNotFoundError for a
    missing dir or no job dirs."""
    from benchmarks.sweep.jobs import load_jobs
    from vmsctl.jobs.jobfiles import write_atomic

    root = Path(directory)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory (expected a Hydra sweep dir)")
    jobs = load_jobs(root) if jobs is None else jobs
    if not jobs:
        raise FileNotFoundError(f"{root}: no job dirs (no .hydra/config.yaml below it)")
    frame = runs_frame(jobs)
    by = group_keys(frame, jobs)
    st, pw = describe(frame, by, metrics), pairwise(frame, by, metrics)
    head = (f"Per law and metric over {frame['seed'].nunique()} seed(s): mean, median and the "
            f"95 % percentile-bootstrap interval of the mean (scipy.stats.bootstrap, "
            f"{N_RESAMPLES} resamples, random_state={RANDOM_STATE}); not_ok runs are left "
            f"out of n.\n\n")
    write_atomic(root / "stats.csv", st.to_csv(index=False).encode())
    write_atomic(root / "stats.md", (head + _markdown(st) + "\n").encode())
    phead = ("Laws paired by seed: Wilcoxon signed-rank test (two-sided), p_holm: Holm-"
             "corrected across the pairs of each metric; effect: median paired ratio "
             "law_a / law_b.\n\n")
    write_atomic(root / "pairwise.csv", pw.to_csv(index=False).encode())
    write_atomic(root / "pairwise.md", (phead + _markdown(pw) + "\n").encode())
    if figures:
        write_figure(frame, root, by)
    if not quiet:
        print(_markdown(st))
        print(_markdown(pw))
        print(f"wrote {root}/stats.{{csv,md}}, pairwise.{{csv,md}}"
              + (", stats.{png,pdf}" if figures else ""))
    return {"stats": st, "pairwise": pw}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.stats",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep dir (experiment=montecarlo, or any sweep over seeds)")
    p.add_argument("--metrics", default=",".join(METRICS),
                   help="comma-separated metrics.json keys (default: %(default)s)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    a = p.parse_args(argv)
    metrics = tuple(m.strip() for m in a.metrics.split(",") if m.strip())
    try:
        write_stats(a.dir, figures=not a.no_figures, quiet=a.quiet, metrics=metrics)
    except (FileNotFoundError, NotADirectoryError, PermissionError) as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
