"""The paper's claims as code: ``python -m benchmarks.claims DIR``.

Dyrhaug et al. (2023) make qualitative claims beside Table 2 (SPEC §4: SMC and CSMA track far
better than the standard and hydrodynamic laws; SMC chatters and uses about an order of
magnitude more energy; CSMA's inputs are close to the standard law's). :data:`CLAIMS` holds
them as data: an id, the statement, and the comparisons on metrics.json keys that decide it,
each a ratio ``metric(a) / metric(b)`` of two laws against a threshold (:class:`Comparison`).
A claim holds when every comparison does.

Evaluated at the end of every Table-2-like sweep (``benchmarks.sweep.aggregate.write_aggregate``,
``experiment=montecarlo``) and by this CLI, per plant and per value of any other swept key
(e.g. ``controller.gain_set``), into DIR:

- ``claims.csv``, ``claims.md``: one row per claim and group: ``id, statement, plant`` (the
  group's swept keys), ``numbers`` (each ratio, and its interval where the sweep has several
  seeds), ``holds`` (``yes`` / ``no`` / ``not evaluated``), ``cause`` and ``method``.

Rules (docs/claims.md):

- a claim whose laws are not all in the sweep is ``not evaluated`` (not a failure);
- a run that ``failed`` or is ``missing`` makes its claims ``not evaluated``, with the run's
  message as the cause; a ``diverged`` or ``lost`` run (its steady-state error above its
  initial error) makes them fail (losing control is a finding);
- one seed per law (the paper's Table 2): the point ratio decides; several seeds (Monte Carlo):
  the 95 % bootstrap interval of the median paired ratio (laws paired by seed,
  :func:`benchmarks.sweep.stats.bootstrap_ci`) must lie on the claim's side of the threshold;
- ``cause`` (for a claim that fails): the diagnostics the runs recorded that exceed the run's
  own warning thresholds (``warnings.*``, :mod:`vmsctl.sim.diagnostics`): the saturated fraction
  of an actuator group, a negative sliding-condition margin K'_s - |Jbar_i^+T f| (with when),
  the active-set switch rate near the singular-value cut-off, the status, and any other
  warning the run recorded (e.g. a joint pinned at its limit, an error above the initial one);
  the actuators pinned at a limit come from the runs' time series, read for at most the first
  :data:`PINNED_RUNS` runs of a law (in job order; a 1000-run study would read 1000 files per
  law), once per run.
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["Comparison", "Claim", "CLAIMS", "CLAIM_COLUMNS", "evaluate", "evaluate_group",
           "diagnostics", "contrasts", "pinned_actuators", "write_claims", "summary_line",
           "after_sweep", "after_study", "PAPER_WORDS", "paper_ratios", "readme_table", "main"]

CLAIM_COLUMNS = ("id", "statement", "plant", "numbers", "holds", "cause", "method")
HOLDS, FAILS, NOT_EVALUATED = "yes", "no", "not evaluated"


@dataclass(frozen=True)
class Comparison:
    """``metric(a) / metric(b)`` against ``threshold``: ``op`` ``"<="`` (ratio <= threshold),
    ``">="`` (ratio >= threshold) or ``"within"`` (|ratio - 1| <= threshold)."""

    metric: str
    a: str
    b: str
    op: str
    threshold: float

    def bounds(self) -> tuple[float, float]:
        """The accepted interval of the ratio."""
        if self.op == "<=":
            return -math.inf, self.threshold
        if self.op == ">=":
            return self.threshold, math.inf
        return 1.0 - self.threshold, 1.0 + self.threshold

    def accepts(self, low: float, high: float) -> bool:
        """True where the ratio's interval [low, high] (a point: low = high) lies inside
        :meth:`bounds`."""
        lo, hi = self.bounds()
        return bool(math.isfinite(low) and math.isfinite(high) and lo <= low and high <= hi)

    def need(self) -> str:
        if self.op == "within":
            return f"within {1 - self.threshold:.3g}..{1 + self.threshold:.3g}"
        return f"{self.op} {self.threshold:.3g}"


@dataclass(frozen=True)
class Claim:
    id: str
    statement: str
    comparisons: tuple[Comparison, ...]

    @property
    def laws(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(law for c in self.comparisons for law in (c.a, c.b)))


def _all_pairs(metric, lows, highs, op, threshold) -> tuple[Comparison, ...]:
    return tuple(Comparison(metric, a, b, op, threshold) for a in lows for b in highs)


_GROUPS = ("energy_thrusters", "energy_joints")
_TV = ("total_variation_thrusters", "total_variation_joints")
_ROBUST, _MODEL = ("smc", "csma"), ("standard", "hydrodynamic")

#: SPEC §4 / §8, in §4's order. Thresholds are the paper's words made numbers ("far better":
#: 3x, "about an order of magnitude": 3x for energy and 10x for the inputs' total variation,
#: "close": 50 %); see docs/claims.md. Never tune them to make a claim hold.
CLAIMS: tuple[Claim, ...] = (
    Claim("robust_beats_standard",
          "SMC (14) and CSMA (16) mean ee position error at least 3x below (12) and (13)",
          _all_pairs("pos_mean_cm", _ROBUST, _MODEL, "<=", 1 / 3)),
    Claim("hydro_no_worse", "(13) mean ee position error <= (12)'s within 10 %",
          (Comparison("pos_mean_cm", "hydrodynamic", "standard", "<=", 1.10),)),
    Claim("smc_beats_csma", "SMC (14) mean ee position error <= CSMA (16)'s",
          (Comparison("pos_mean_cm", "smc", "csma", "<=", 1.0),)),
    Claim("smc_energy", "SMC energy at least 3x CSMA's (thrusters and joints)",
          tuple(Comparison(m, "smc", "csma", ">=", 3.0) for m in _GROUPS)),
    Claim("csma_energy", "CSMA energy within 50 % of (12)'s (thrusters and joints)",
          tuple(Comparison(m, "csma", "standard", "within", 0.5) for m in _GROUPS)),
    Claim("smc_chatters", "SMC input total variation at least 10x CSMA's (thrusters and joints)",
          tuple(Comparison(m, "smc", "csma", ">=", 10.0) for m in _TV)),
    Claim("orientation_follows",
          "the same ordering in mean ee orientation error: SMC <= CSMA < (12), (13)",
          (Comparison("ori_mean", "smc", "csma", "<=", 1.0),
           *_all_pairs("ori_mean", _ROBUST, _MODEL, "<=", 1.0))),
)


#: what the paper says for each claim (Dyrhaug et al. 2023, Section 6; SPEC §4)
PAPER_WORDS = {
    "robust_beats_standard": "SMC and CSMA track far better than (12), (13)",
    "hydro_no_worse": "(13) 1.50 cm vs (12) 1.56 cm (Table 2)",
    "smc_beats_csma": "SMC converges (close) to zero, CSMA is ultimately bounded",
    "smc_energy": "SMC uses about an order of magnitude more energy",
    "csma_energy": "CSMA's energy within 5 % of (12)'s, joints about +13 %",
    "smc_chatters": "SMC chatters",
    "orientation_follows": "orientation 1.03e-2, 1.03e-2, 0.13e-2, 0.16e-2 (Table 2)",
}
_PAPER_COLUMN = {"pos_mean_cm": 0, "ori_mean": 3}  # in benchmarks.sweep.aggregate.PAPER_TABLE2


def paper_ratios(claim: Claim) -> str:
    """The claim's ratios on the paper's own Table 2 (position and orientation means; the
    paper gives no energy numbers): e.g. ``smc/standard 0.0449, ...``; "" where none."""
    from benchmarks.sweep.jobs import PAPER_TABLE2

    out = []
    for c in claim.comparisons:
        col = _PAPER_COLUMN.get(c.metric)
        if col is not None and c.a in PAPER_TABLE2 and c.b in PAPER_TABLE2:
            out.append(f"{c.a}/{c.b} {_fmt(PAPER_TABLE2[c.a][col] / PAPER_TABLE2[c.b][col])}")
    return ", ".join(out)


# ---------------------------------------------------------------------------- one group
def _ratio_interval(frame: pd.DataFrame, c: Comparison, interval: bool
                    ) -> tuple[float, float, float, int]:
    """(ratio, low, high, pairs) of ``c`` over ``frame``: the point ratio of the laws' single
    runs, or (``interval``) the median paired ratio over the seeds with its bootstrap
    interval. Pairs where both values are 0 (an actuator group the plant lacks) are dropped."""
    from benchmarks.sweep.stats import bootstrap_ci, paired

    a, b = paired(frame, c.a, c.b, c.metric)
    keep = ~((a == 0) & (b == 0))
    a, b = a[keep], b[keep]
    if len(a) == 0:
        return math.nan, math.nan, math.nan, 0
    with np.errstate(divide="ignore", invalid="ignore"):
        r = a / b
    if not interval or len(r) < 2:
        med = float(np.median(r))
        return med, med, med, len(r)
    if not np.all(np.isfinite(r)):
        return float(np.median(r)), math.nan, math.nan, len(r)
    lo, hi = bootstrap_ci(r, np.median)
    return float(np.median(r)), lo, hi, len(r)


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def _status_of(frame: pd.DataFrame, law: str) -> list[tuple[str, str]]:
    """(status, message) of each run of ``law`` that did not end ``ok``."""
    rows = frame[(frame["law"] == law) & (frame["status"] != "ok")]
    return [(str(s), str(m or "")) for s, m in zip(rows["status"], rows.get(
        "message", [""] * len(rows)), strict=True)]


def evaluate_group(frame: pd.DataFrame, claim: Claim, interval: bool, diagnose=None) -> dict:
    """``numbers, holds, cause, method`` of ``claim`` over the runs of one group (``frame``:
    :func:`benchmarks.sweep.stats.runs_frame` rows plus ``message``); ``diagnose(law)`` -> the
    diagnostic causes of a law's runs (list of str)."""
    method = "interval (median paired ratio, 95 % bootstrap)" if interval else "point"
    present = set(frame["law"])
    missing = [law for law in claim.laws if law not in present]
    if missing:
        return dict(numbers="", holds=NOT_EVALUATED, method=method,
                    cause="not in the sweep: " + ", ".join(missing))
    status = {law: _status_of(frame, law) for law in claim.laws}
    # a lost run (it ended further from its target than it started) counts like a diverged
    # one: the law lost control, so its comparisons fail (the diagnostics give the cause)
    unfinished = [f"{law} {s}: {m}".rstrip(": ") for law in claim.laws
                  for s, m in status[law] if s not in ("diverged", "lost")]
    if unfinished:
        return dict(numbers="", holds=NOT_EVALUATED, method=method,
                    cause="; ".join(dict.fromkeys(unfinished)))
    diverged = {law: v for law, v in status.items() if v}  # every run here diverged or lost
    numbers: dict[tuple[str, str], list[str]] = {}  # (metric, need) -> ratio texts
    failing = []
    for c in claim.comparisons:
        gone = [", ".join(f"{law} {s} ({n} run{'s' * (n > 1)})" for s in ("diverged", "lost")
                          if (n := sum(x == s for x, _ in v)))
                for law, v in diverged.items() if law in (c.a, c.b)]
        if gone:
            numbers.setdefault((c.metric, c.need()), []).append(
                f"{c.a}/{c.b}: " + ", ".join(gone))
            failing.append(c)
            continue
        r, lo, hi, n = _ratio_interval(frame, c, interval)
        if n == 0:
            continue
        text = f"{c.a}/{c.b} = {_fmt(r)}"
        if interval:
            text += f" [{_fmt(lo)}, {_fmt(hi)}] (n={n})"
        numbers.setdefault((c.metric, c.need()), []).append(text)
        if not c.accepts(lo, hi):
            failing.append(c)
    if not numbers:
        return dict(numbers="", holds=NOT_EVALUATED, method=method,
                    cause="no finite values of " + ", ".join(
                        dict.fromkeys(c.metric for c in claim.comparisons)))
    cause = ""
    if failing:
        laws = dict.fromkeys(law for c in failing for law in (c.a, c.b))
        found = [f"{law}: {d}" for law in laws for d in (diagnose(law) if diagnose else [])]
        found += [d for c in failing for d in contrasts(frame, c.a, c.b)]
        cause = "; ".join(dict.fromkeys(found)) or "no recorded diagnostic names one"
    text = "; ".join(f"{metric} {', '.join(r)} (need {need})"
                     for (metric, need), r in numbers.items())
    return dict(numbers=text, holds=FAILS if failing else HOLDS, cause=cause, method=method)


# ---------------------------------------------------------------------------- causes
def _median(frame: pd.DataFrame, law: str, key: str) -> float:
    if key not in frame:
        return math.nan
    x = frame.loc[frame["law"] == law, key].to_numpy(dtype=float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if len(x) else math.nan


def contrasts(frame: pd.DataFrame, a: str, b: str) -> list[str]:
    """Where two laws' diagnostics differ markedly, even below the warning thresholds (median
    over the runs): a saturated fraction at least 5 % and at least twice the other's, or at
    least 3 more active-set switches and at least twice as many; e.g. ``hydrodynamic:
    thrusters saturated 14 % of the run vs standard's 1 %``."""
    out = []
    for hi, lo in ((a, b), (b, a)):
        for group in ("thrusters", "joints"):
            vh = _median(frame, hi, f"saturated_fraction_{group}")
            vl = _median(frame, lo, f"saturated_fraction_{group}")
            if vh >= 0.05 and vh >= 2 * vl:
                out.append(f"{hi}: {group} saturated {100 * vh:.0f} % of the run vs {lo}'s "
                           f"{100 * vl:.0f} %")
        nh = _median(frame, hi, "active_set_switches")
        nl = _median(frame, lo, "active_set_switches")
        if nh >= nl + 3 and nh >= 2 * nl:
            out.append(f"{hi}: {nh:.0f} active-set switches vs {lo}'s {nl:.0f}")
    return out


#: warning kinds whose numbers :func:`diagnostics` states itself from the metrics
_OWN_KINDS = ("saturation", "sliding condition", "active-set switching", "boundary layer")


def _threshold(config: dict, key: str, default: float) -> float:
    v = (config.get("warnings") or {}).get(key, default) if isinstance(config, dict) else default
    return float(v) if isinstance(v, int | float) else default


def diagnostics(metrics: dict, config: dict) -> list[str]:
    """The measured causes a run's metrics name (module docstring), each with its number."""
    out: list[str] = []
    status = metrics.get("status")
    if status not in (None, "ok"):
        out.append(f"status {status}" + (f" ({metrics['message']})"
                                          if metrics.get("message") else ""))
    sat = _threshold(config, "saturation", 0.25)
    for group in ("thrusters", "joints"):
        f = metrics.get(f"saturated_fraction_{group}")
        if isinstance(f, float) and f > sat:
            out.append(f"{group} saturated {100 * f:.0f} % of the run")
    floor = _threshold(config, "sliding_margin", 0.0)
    low = {k: v for k, v in metrics.items() if k.startswith("sliding_margin_")
           and not k.endswith("_t") and isinstance(v, float) and v < floor}
    if low:  # the worst task, and how many violate the condition
        k = min(low, key=low.get)
        t = metrics.get(f"{k}_t")
        when = f" at t = {t:.3g} s" if isinstance(t, float) else ""
        more = f" (below {floor:g} on {len(low)} tasks)" if len(low) > 1 else ""
        out.append(f"sliding margin {k[len('sliding_margin_'):]} {_fmt(low[k])}{when}{more}")
    rate = metrics.get("active_set_switch_rate")
    if isinstance(rate, float) and rate > _threshold(config, "switch_rate", 5.0):
        out.append(f"{_fmt(rate)} active-set switches per s (cut-off "
                   f"sv_tol = {(config.get('controller') or {}).get('sv_tol', '?')})")
    for w in metrics.get("warnings") or ():
        kind = str(w).split(":", 1)[0].strip()
        if kind not in _OWN_KINDS:
            out.append(str(w).split(" (>", 1)[0])
    return out


def _longest_run(flags: np.ndarray) -> tuple[int, int]:
    """(start, length) of the longest stretch of True in ``flags`` ((0, 0) for none)."""
    best, run_start = (0, 0), None
    for i, f in enumerate(np.append(flags, False)):
        if f and run_start is None:
            run_start = i
        elif not f and run_start is not None:
            if i - run_start > best[1]:
                best = (run_start, i - run_start)
            run_start = None
    return best


#: the runs of a law (first in job order) whose time series a failing claim's cause reads
PINNED_RUNS = 8


def pinned_actuators(job_dir: str | Path, transient: float, threshold: float,
                     most: int = 4) -> list[str]:
    """The actuators at a limit for more than ``threshold`` of the steady state (t >=
    ``transient``), from the run's ``timeseries.csv.gz`` (its ``sat_<actuator>`` flags), as one
    line, most-pinned first, e.g. ``at a limit in the steady state: motor5 100 % (longest from
    t = 1.9 s for 5.1 s), motor3 88 % (...) and 2 more``; [] where none is (or the run
    recorded no time series)."""
    path = Path(job_dir) / "timeseries.csv.gz"
    if not path.is_file():
        return []
    ts = pd.read_csv(path, usecols=lambda c: c == "t" or c.startswith("sat_"))
    flags = [c for c in ts.columns if c.startswith("sat_")]
    if "t" not in ts or not flags:
        return []
    t = ts["t"].to_numpy(dtype=float)
    ss = t >= transient - 1e-12
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    found = []
    for c in flags:
        f = ts[c].to_numpy() != 0
        frac = float(f[ss].mean()) if ss.any() else math.nan
        if frac > threshold:
            i, n = _longest_run(f)
            found.append((frac, f"{c[4:]} {100 * frac:.0f} % (longest from t = {t[i]:.3g} s "
                                f"for {n * dt:.3g} s)"))
    if not found:
        return []
    found.sort(key=lambda x: -x[0])
    more = f" and {len(found) - most} more" if len(found) > most else ""
    return ["at a limit in the steady state: " + ", ".join(x[1] for x in found[:most]) + more]


# ---------------------------------------------------------------------------- the sweep
def _frame(jobs) -> tuple[pd.DataFrame, list[str], dict]:
    """Runs frame (with messages), its grouping keys, and each law's (metrics, config) list."""
    from benchmarks.sweep.stats import group_keys, runs_frame

    frame = runs_frame(jobs)
    frame["message"] = [str(j.metrics.get("message", "") or "") for j in jobs]
    by = group_keys(frame, jobs)
    if "plant" not in by and frame["plant"].nunique() > 1:
        by = ["plant", *by]
    return frame, by, {str(j.dir): j for j in jobs}


def evaluate(jobs, claims: tuple[Claim, ...] = CLAIMS) -> pd.DataFrame:
    """:data:`CLAIM_COLUMNS` (the group's swept keys after ``plant``) per group and claim,
    for the :class:`benchmarks.sweep.aggregate.Job` list of a sweep."""
    from benchmarks.sweep.stats import several_seeds

    frame, by, by_dir = _frame(jobs)
    interval = several_seeds(frame, [k for k in by if k != "plant"])
    groups = [((), frame)] if not by else list(frame.groupby(by, sort=False, dropna=False))
    rows = []
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        extra = {k: v for k, v in zip(by, key, strict=True) if k != "plant"}
        plant = ", ".join(str(p) for p in dict.fromkeys(g["plant"]))

        @functools.cache
        def diagnose(law, g=g):
            found = []
            for i, name in enumerate(g.loc[g["law"] == law, "job"]):
                j = by_dir[name]
                found += diagnostics(j.metrics, j.config)
                if i < PINNED_RUNS:
                    transient = (j.config.get("scenario") or {}).get("transient", 0.0)
                    found += pinned_actuators(j.dir, float(transient),
                                              _threshold(j.config, "saturation", 0.25))
            return list(dict.fromkeys(found))

        for claim in claims:
            res = evaluate_group(g, claim, interval, diagnose)
            rows.append({"id": claim.id, "statement": claim.statement, "plant": plant,
                         **extra, **res})
    cols = ["id", "statement", "plant", *[k for k in by if k != "plant"], *CLAIM_COLUMNS[3:]]
    return pd.DataFrame(rows, columns=cols)


def _markdown(df: pd.DataFrame) -> str:
    from tabulate import tabulate

    return tabulate(df.fillna("").astype(str), headers="keys", tablefmt="github",
                    showindex=False, disable_numparse=True)


def write_claims(directory: str | Path, jobs=None, quiet: bool = True) -> pd.DataFrame:
    """claims.csv and claims.md in ``directory`` (its job dirs, or ``jobs`` already read);
    the table. FileNotFoundError for a missing dir or one without job dirs."""
    from benchmarks.sweep.jobs import load_jobs
    from vmsctl.jobs.jobfiles import write_atomic

    root = Path(directory)
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such directory (expected a Hydra sweep dir)")
    jobs = load_jobs(root) if jobs is None else jobs
    if not jobs:
        raise FileNotFoundError(f"{root}: no job dirs (no .hydra/config.yaml below it)")
    df = evaluate(jobs)
    write_atomic(root / "claims.csv", df.to_csv(index=False).encode())
    counts = df["holds"].value_counts()
    head = ("The paper's claims (Dyrhaug et al. 2023, Section 6; SPEC §4) checked on this "
            f"sweep: {counts.get(HOLDS, 0)} hold, {counts.get(FAILS, 0)} fail, "
            f"{counts.get(NOT_EVALUATED, 0)} not evaluated. Ratios are law_a / law_b of the "
            "metric; thresholds and rules: docs/claims.md (benchmarks/sweep/claims.py).\n\n")
    write_atomic(root / "claims.md", (head + _markdown(df) + "\n").encode())
    if not quiet:
        print(_markdown(df[["id", "plant", *df.columns[3:-4], "holds", "numbers", "cause"]]))
        print(f"wrote {root}/claims.{{csv,md}}")
    return df


def summary_line(df: pd.DataFrame) -> str:
    """``claims: N hold, M fail, K not evaluated``."""
    c = df["holds"].value_counts()
    return (f"claims: {c.get(HOLDS, 0)} hold, {c.get(FAILS, 0)} fail, "
            f"{c.get(NOT_EVALUATED, 0)} not evaluated")


def after_sweep(directory: str | Path, jobs=None, figures: bool = True) -> str:
    """At a Table-2-like sweep's end: claims.{csv,md} and, where some law has runs at several
    seeds, stats.{csv,md} and pairwise.{csv,md} (:func:`benchmarks.sweep.stats.write_stats`). The
    line to print. An error here never loses the sweep's tables: it is printed to stderr with
    the command that retries it, and named in the line returned."""
    from benchmarks.sweep import stats

    root = Path(directory)
    try:
        df = write_claims(root, jobs)
        line = f"{summary_line(df)}: wrote {root}/claims.{{csv,md}}"
        frame = stats.runs_frame(jobs) if jobs is not None else None
        if frame is not None and stats.several_seeds(frame, stats.group_keys(frame, jobs)):
            stats.write_stats(root, figures=figures, jobs=jobs)
            line += ", stats.{csv,md}, pairwise.{csv,md}" + (", stats.{png,pdf}"
                                                             if figures else "")
        return line
    except Exception as exc:
        msg = (f"vmsctl: claims of {root} failed ({type(exc).__name__}: {exc}); the tables are "
               f"intact, rerun: python -m benchmarks.claims {root}")
        print(msg, file=sys.stderr, flush=True)
        return msg


def after_study(directory: str | Path, kind: str, figures: bool = True, jobs=None) -> str:
    """At a study's end (:func:`benchmarks.sweep.robustness.aggregate_study`): ``montecarlo``:
    stats.{csv,md}, pairwise.{csv,md} and claims.{csv,md} (judged on the intervals);
    ``robustness``: the statistics only, and only where a cell has runs at several seeds (the
    claims are the paper's point, not a grid's). The line to print; errors as
    :func:`after_sweep`."""
    from benchmarks.sweep import stats
    from benchmarks.sweep.jobs import load_jobs

    root = Path(directory)
    try:
        jobs = load_jobs(root) if jobs is None else jobs
        frame = stats.runs_frame(jobs)
        parts = []
        if kind == "montecarlo" or stats.several_seeds(frame, stats.group_keys(frame, jobs)):
            stats.write_stats(root, figures=figures, jobs=jobs)
            parts.append("stats.{csv,md}, pairwise.{csv,md}" + (", stats.{png,pdf}"
                                                                if figures else ""))
        head = ""
        if kind == "montecarlo":
            df = write_claims(root, jobs)
            head = f"{summary_line(df)}; "
            parts.insert(0, "claims.{csv,md}")
        return f"{head}wrote {root}/" + ", ".join(parts) if parts else ""
    except Exception as exc:
        msg = (f"vmsctl: statistics of {root} failed ({type(exc).__name__}: {exc}); the "
               f"tables are intact, rerun: python -m benchmarks.stats {root}")
        print(msg, file=sys.stderr, flush=True)
        return msg


# ---------------------------------------------------------------------------- README
def _read_claims(path: str | Path) -> pd.DataFrame:
    """claims.csv of a sweep dir, or beside a claims.md / claims.csv path."""
    p = Path(path)
    csv = p / "claims.csv" if p.is_dir() else p.with_suffix(".csv")
    if not csv.is_file():
        raise FileNotFoundError(f"{csv}: no such file (run python -m benchmarks.claims DIR)")
    return pd.read_csv(csv, keep_default_na=False)


def readme_table(path: str | Path) -> str:
    """The README's "Results against the paper" table (markdown) from the main job's claims
    (a sweep dir, or its claims.md / claims.csv): claim, the paper's statement, our numbers,
    holds, cause."""
    df = _read_claims(path)
    known = {c.id: c for c in CLAIMS}
    lines = ["| claim | the paper | vmsctl | holds | cause |", "|---|---|---|---|---|"]
    for r in df.itertuples():
        where = f" ({r.plant})" if getattr(r, "plant", "") else ""
        paper = PAPER_WORDS.get(r.id, "")
        ratios = paper_ratios(known[r.id]) if r.id in known else ""
        paper += f"; ratios on Table 2: {ratios}" if ratios else ""
        cells = [f"`{r.id}`: {r.statement}", paper, (r.numbers or "-") + where, r.holds,
                 r.cause or ""]
        lines.append("| " + " | ".join(str(c).replace("|", "/") for c in cells) + " |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.claims",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a Table-2-like sweep dir (multirun/...)")
    p.add_argument("--readme-table", action="store_true",
                   help="print the README's 'Results against the paper' table from DIR's "
                        "claims.csv (DIR: a sweep dir, or its claims.md) instead")
    p.add_argument("-q", "--quiet", action="store_true")
    a = p.parse_args(argv)
    try:
        if a.readme_table:
            print(readme_table(a.dir), end="")
        else:
            write_claims(a.dir, quiet=a.quiet)
    except (FileNotFoundError, NotADirectoryError, PermissionError) as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
