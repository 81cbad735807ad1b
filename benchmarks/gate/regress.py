"""Compare a Table 2 run against a stored baseline:
``python -m benchmarks.regress --baseline FILE --table FILE``.

Both files are Table 2 CSVs as written by :mod:`benchmarks.sweep.aggregate` (``DIR/table2.csv``; the
stored baseline is ``benchmarks/baselines/table2.csv``). Only our rows (``source == "vmsctl"``;
every row when a file has no ``source`` column) are compared; the paper's rows are ignored.

Matching. Rows are matched on the key columns: ``--keys a,b,...`` or, by default,
``controller`` plus every other column present in both files that is not a metric and not one
of :data:`NON_KEY_COLUMNS` (``source, equation, status, job, message, warnings``), i.e.
``model_error, disturbance`` and any further swept key. Key values are compared as text
(numbers canonicalised, so ``1`` matches ``1.0``). Two rows of one file with the same key are
unusable input (pass ``--keys`` with the column that tells them apart).

Checks, per matched row:

- ``status`` must be the same (``ok -> diverged`` and the like always fail);
- each metric passes when ``|new - base| <= atol + rtol * |base|``; NaN vs NaN is equal (both
  rows diverged), NaN vs a number fails;
- a baseline row missing from the table fails; a table row not in the baseline is reported
  (``EXTRA``) and does not fail.

Tolerances, from a measured spread (the comment above :data:`MEASURED_SPREAD`; docs/gate.md):
each law's rows get :data:`CONTROLLER_TOLERANCES`, twice the largest relative difference its
metrics showed when the committed gates were rerun under other OpenBLAS kernels
(``OPENBLAS_CORETYPE``) and thread counts, at least :data:`RTOL_FLOOR` (1e-9), with absolute
floors of 1e-9 in each metric's unit (1e-12 for ``ori_*``). CSMA (16) and the baselines
(sta, gsta, osc, osc_successive, tpik): 1e-9 (measured <= 1.8e-11). Standard (12) and
hydrodynamic (13): 1e-5 to 1.3e-2 (the UVMS, whose wrist sits at a joint limit, moves by up to
0.63 % in thruster energy). SMC (14): pos_mean 0.17 %, pos_max 3.2 %, pos_std 6.6 %, ori_*
22-68 %, energy 2 % / 2.4 %, pos_rate 10 % (:data:`RTOL_RATE_SMC`). A law not measured (a
user's, against its own baseline) gets :data:`DEFAULT_TOLERANCES`: the largest of the
continuous laws' (0.11 % error metrics, 1.3 % energies, 0.52 % pos_rate). +50 % on any
measured law's ``pos_mean_cm`` fails the gate.

``pos_rate`` is compared only where the baseline has the column (:data:`OPTIONAL_METRICS`).

``--rtol X`` sets rtol of every metric (every controller), ``--atol-pos-cm X`` the atol of
``pos_mean_cm`` and ``pos_max_cm``, ``--metric-tol [CONTROLLER/]NAME=RTOL[:ATOL]``
(repeatable) one metric's rtol (and atol), for every controller or only for ``CONTROLLER``'s
rows;
later wins, in that order. ``--metrics a,b`` restricts the metrics compared (a column outside
the eight known metrics gets rtol :data:`RTOL_ERROR` and atol 0 unless ``--metric-tol`` says).

Output (stdout): a header naming the files and keys, a diff table (one line per row and
check: keys, check, baseline, new, abs diff, rel diff, tolerance, result), one ``FAIL ...``
line per failed check (``FAIL smc/paper/paper pos_mean_cm: 0.0712 -> 0.09 (+26.4 %, tol
5 % + 0.005 = 0.00856)``), ``EXTRA ...`` lines, and a summary line.

Exit codes: 0 all within tolerance, 1 otherwise, 2 unusable input (missing or unreadable file,
missing key/metric/status column, duplicate keys, no rows of ours in the baseline): one line on
stderr naming the file and what is wrong.

Python API: :func:`compare` (two DataFrames -> :class:`Report`), :func:`read_table`,
:func:`main`.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from tabulate import tabulate

__all__ = [
    "METRICS", "ERROR_METRICS", "ENERGY_METRICS", "RATE_METRICS", "OPTIONAL_METRICS",
    "NON_KEY_COLUMNS", "RTOL_ERROR", "RTOL_ENERGY", "MEASURED_SPREAD", "SPREAD_FACTOR",
    "RTOL_FLOOR", "measured_tolerance",
    "ATOL_POS_CM", "ATOL_POS_STD_MM", "ATOL_ORI", "ATOL_ENERGY", "RTOL_RATE_SMC", "ATOL_RATE",
    "DEFAULT_TOLERANCES",
    "CONTROLLER_TOLERANCES",
    "Tolerance", "Check", "Report", "RegressInputError", "compare", "read_table",
    "resolve_tolerances", "main",
]

# ---------------------------------------------------------------------------- constants
ERROR_METRICS = ("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max", "ori_std")
ENERGY_METRICS = ("energy_thrusters", "energy_joints")
#: the steady-state decay rate of the ee position error (1/s; SMC's round-off-stable statistic)
RATE_METRICS = ("pos_rate",)
#: the metrics always compared by default (Table 2's and the energies)
METRICS = (*ERROR_METRICS, *ENERGY_METRICS)
#: compared by default too, where the baseline has the column (a baseline from before they
#: existed still gates the others); with METRICS the columns of
#: ``benchmarks.sweep.aggregate.METRIC_COLUMNS``
OPTIONAL_METRICS = RATE_METRICS
#: columns never used as match keys by default (``job`` and ``message`` are per-run text)
NON_KEY_COLUMNS = ("source", "equation", "status", "job", "message", "warnings")
#: the value of ``source`` that marks our rows
OURS = "vmsctl"

# Tolerances, from a measured spread (issue 27 item 2; docs/gate.md has the commands). The
# closed loop is deterministic on one machine (bit-identical reruns); what varies across
# platforms is floating-point round-off in BLAS/LAPACK (OpenBLAS picks its kernels by CPU). The
# short gates (table2_short, table2_uvms_short, table2_space_short, baselines_short) and the
# 20 s table2 were rerun on one machine (AMD EPYC, OpenBLAS 0.3.30/0.3.31) under
# OPENBLAS_CORETYPE = (default: Haswell), Sandybridge, Prescott (threadpoolctl reports Katmai)
# and OPENBLAS_NUM_THREADS = 1, 2, and compared with the committed baselines (made on another
# machine). MEASURED_SPREAD is the largest relative difference |new - base| / |base| per law and
# metric over those reruns; a law's rtol is SPREAD_FACTOR times it, at least RTOL_FLOOR.
#: the measured largest relative spread per law and metric (see above; 0: bit-identical)
MEASURED_SPREAD: dict[str, dict[str, float]] = {
    # continuous laws on the AIAUV and the space plant: <= 2e-11; on the UVMS, whose wrist
    # sits at its joint limit (a constraint), up to 6.3e-3 (energy_thrusters, Prescott)
    "standard": {"pos_mean_cm": 1.5e-5, "pos_max_cm": 1.4e-5, "pos_std_mm": 4.9e-4,
                 "ori_mean": 5.3e-6, "ori_max": 4.6e-6, "ori_std": 7.0e-5,
                 "energy_thrusters": 3.9e-3, "energy_joints": 3.4e-4, "pos_rate": 2.6e-3},
    "hydrodynamic": {"pos_mean_cm": 1.1e-5, "pos_max_cm": 9.8e-6, "pos_std_mm": 5.6e-4,
                     "ori_mean": 1.1e-6, "ori_max": 8.3e-7, "ori_std": 4.7e-5,
                     "energy_thrusters": 6.3e-3, "energy_joints": 6.1e-4, "pos_rate": 1.4e-3},
    # SMC (14): sgn(s) turns round-off into another chattering path; space plant's ori_std 34 %,
    # the 20 s table2's pos_mean 8.3e-4 and energy_thrusters 1.0 % (Prescott)
    "smc": {"pos_mean_cm": 8.3e-4, "pos_max_cm": 1.6e-2, "pos_std_mm": 3.3e-2,
            "ori_mean": 1.9e-1, "ori_max": 1.1e-1, "ori_std": 3.4e-1,
            "energy_thrusters": 1.0e-2, "energy_joints": 1.2e-2, "pos_rate": 3.7e-2},
    "csma": dict.fromkeys(("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max",
                           "ori_std", "energy_thrusters", "energy_joints", "pos_rate"), 1.4e-12),
    # the baselines beyond Table 1 (baselines_short): <= 1.8e-11 (tpik's energy_joints)
    **{law: dict.fromkeys(("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max",
                           "ori_std", "energy_thrusters", "energy_joints", "pos_rate"), 1.8e-11)
       for law in ("sta", "gsta", "osc", "osc_successive", "tpik")},
}
#: rtol = SPREAD_FACTOR x the measured spread (a margin for CPUs not measured) ...
SPREAD_FACTOR = 2.0
#: ... and at least this (the metrics' own round-off across BLAS builds: pos_rate's dot
#: product differs in its last bit between the committed baselines' machine and this one)
RTOL_FLOOR = 1e-9
#: relative tolerance of the pose error metrics of a law not measured (the largest of the
#: continuous laws' rtols; a user's law gated against its own baseline)
RTOL_ERROR = SPREAD_FACTOR * max(MEASURED_SPREAD[law][m] for law in ("standard", "hydrodynamic")
                                 for m in ("pos_mean_cm", "pos_max_cm", "pos_std_mm",
                                           "ori_mean", "ori_max", "ori_std"))
#: relative tolerance of the energy proxies of a law not measured (likewise)
RTOL_ENERGY = SPREAD_FACTOR * max(MEASURED_SPREAD[law][m] for law in ("standard", "hydrodynamic")
                                  for m in ("energy_thrusters", "energy_joints"))
#: absolute floors (a metric whose baseline is 0 or nearly so), in each metric's unit: far
#: below any measured difference of a number that is not 0
ATOL_POS_CM = 1e-9
ATOL_POS_STD_MM = 1e-9
ATOL_ORI = 1e-12
ATOL_ENERGY = 1e-9
ATOL_RATE = 1e-9
#: SMC's pos_rate: the larger of 2 x the kernels' spread (3.7 %) and 2 x the range over the
#: qpos-perturbed starts of issue 18 (4.8 %, benchmarks/baselines/README.md)
RTOL_RATE_SMC = 0.1

_NA_TEXT = frozenset({"", "nan", "-nan", "na", "n/a", "<na>", "null", "none"})
_ATOL = {"pos_mean_cm": ATOL_POS_CM, "pos_max_cm": ATOL_POS_CM, "pos_std_mm": ATOL_POS_STD_MM,
         "ori_mean": ATOL_ORI, "ori_max": ATOL_ORI, "ori_std": ATOL_ORI,
         "energy_thrusters": ATOL_ENERGY, "energy_joints": ATOL_ENERGY, "pos_rate": ATOL_RATE}


@dataclass(frozen=True)
class Tolerance:
    """Pass when ``|new - base| <= atol + rtol * |base|``."""

    rtol: float
    atol: float

    def allowed(self, base: float) -> float:
        return self.atol + self.rtol * abs(base)

    def describe(self) -> str:
        return f"{_pct(self.rtol)} % + {self.atol:g}"


def measured_tolerance(law: str, metric: str) -> Tolerance:
    """``law``'s tolerance of ``metric``: SPREAD_FACTOR x MEASURED_SPREAD, at least
    RTOL_FLOOR, with the metric's absolute floor (SMC's pos_rate: RTOL_RATE_SMC)."""
    if law == "smc" and metric == "pos_rate":
        return Tolerance(RTOL_RATE_SMC, ATOL_RATE)
    rtol = max(RTOL_FLOOR, SPREAD_FACTOR * MEASURED_SPREAD[law][metric])
    return Tolerance(float(f"{rtol:.2g}"), _ATOL[metric])


#: metric -> default :class:`Tolerance` (a law not in MEASURED_SPREAD)
DEFAULT_TOLERANCES: dict[str, Tolerance] = {
    **{m: Tolerance(float(f"{RTOL_ERROR:.2g}"), _ATOL[m]) for m in ERROR_METRICS},
    **{m: Tolerance(float(f"{RTOL_ENERGY:.2g}"), _ATOL[m]) for m in ENERGY_METRICS},
    "pos_rate": Tolerance(float(f"{SPREAD_FACTOR * max(MEASURED_SPREAD[law]['pos_rate'] for law in ('standard', 'hydrodynamic')):.2g}"),  # noqa: E501
                          ATOL_RATE),
}


#: controller -> metric -> Tolerance, replacing the defaults for that controller's rows (each
#: measured law's own spread)
CONTROLLER_TOLERANCES: dict[str, dict[str, Tolerance]] = {
    law: {m: measured_tolerance(law, m) for m in spread} for law, spread in MEASURED_SPREAD.items()
}


class RegressInputError(ValueError):
    """Unusable input (exit code 2); the message names the file and what is wrong."""


# ---------------------------------------------------------------------------- results
@dataclass
class Check:
    """One line of the diff table.

    ``kind``: ``metric`` (numbers in ``baseline``/``new``), ``status`` (the two statuses),
    ``missing`` (baseline row absent from the table) or ``extra`` (table row not in the
    baseline; ``passed`` is True, it is only reported)."""

    key: tuple[str, ...]
    check: str
    kind: str
    baseline: Any
    new: Any
    passed: bool
    abs_diff: float = math.nan
    rel_diff: float = math.nan
    tolerance: Tolerance | None = None
    allowed: float = math.nan

    @property
    def result(self) -> str:
        if self.kind == "extra":
            return "EXTRA"
        return "PASS" if self.passed else "FAIL"

    def label(self) -> str:
        return "/".join(v if v != "" else "-" for v in self.key)

    def message(self) -> str:
        """E.g. ``FAIL smc/paper/paper pos_mean_cm: 0.0712 -> 0.09 (+26.4 %, tol 5 % + 0.005 =
        0.00856)``."""
        lab = self.label()
        if self.kind == "missing":
            return f"FAIL {lab}: baseline row missing from the table"
        if self.kind == "extra":
            return f"EXTRA {lab}: row in the table, not in the baseline (not a failure)"
        if self.kind == "status":
            return f"{self.result} {lab} status: {self.baseline} -> {self.new}"
        tol = self.tolerance.describe() if self.tolerance else "?"
        if not math.isnan(self.allowed):
            tol = f"{tol} = {_num(self.allowed)}"
        change = _pct_change(self.rel_diff)
        change = f"{change}, " if change else ""
        return (f"{self.result} {lab} {self.check}: {_num(self.baseline)} -> {_num(self.new)} "
                f"({change}tol {tol})")


@dataclass
class Report:
    """The outcome of :func:`compare`: every check (``rows``), the failed ones (``failures``),
    the table rows absent from the baseline (``extras``) and the exit code (0 or 1)."""

    keys: tuple[str, ...]
    metrics: tuple[str, ...]
    tolerances: dict[str, Tolerance]
    rows: list[Check] = field(default_factory=list)
    n_baseline: int = 0
    n_table: int = 0

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.rows if not c.passed]

    @property
    def extras(self) -> list[Check]:
        return [c for c in self.rows if c.kind == "extra"]

    @property
    def missing(self) -> list[Check]:
        return [c for c in self.rows if c.kind == "missing"]

    @property
    def exit_code(self) -> int:
        return 1 if self.failures else 0

    @property
    def ok(self) -> bool:
        return self.exit_code == 0

    def to_frame(self) -> pd.DataFrame:
        """One row per check: the key columns, ``check, kind, baseline, new, abs_diff,
        rel_diff, rtol, atol, allowed, result`` (``baseline``/``new`` hold text for status,
        missing and extra lines)."""
        recs = []
        for c in self.rows:
            rec = dict(zip(self.keys, c.key, strict=True))
            rec.update(check=c.check, kind=c.kind, baseline=c.baseline, new=c.new,
                       abs_diff=c.abs_diff, rel_diff=c.rel_diff,
                       rtol=c.tolerance.rtol if c.tolerance else math.nan,
                       atol=c.tolerance.atol if c.tolerance else math.nan,
                       allowed=c.allowed, result=c.result)
            recs.append(rec)
        cols = [*self.keys, "check", "kind", "baseline", "new", "abs_diff", "rel_diff", "rtol",
                "atol", "allowed", "result"]
        return pd.DataFrame(recs, columns=cols)

    def format_table(self, only_failures: bool = False) -> str:
        """The diff table (tabulate, ``simple`` format)."""
        lines = []
        for c in self.rows:
            if only_failures and c.passed and c.kind != "extra":
                continue
            if c.kind == "metric":
                base, new = _num(c.baseline), _num(c.new)
                absd = "" if math.isnan(c.abs_diff) and c.passed else _num(c.abs_diff)
                reld = _pct_change(c.rel_diff)
                tol = c.tolerance.describe() if c.tolerance else ""
                if not math.isnan(c.allowed):
                    tol = f"{_num(c.allowed)} ({tol})"
            else:
                base, new, absd, reld, tol = str(c.baseline), str(c.new), "", "", ""
            lines.append([*(v if v != "" else "-" for v in c.key), c.check, base, new, absd,
                          reld, tol, c.result])
        headers = [*self.keys, "check", "baseline", "new", "abs diff", "rel diff", "tolerance",
                   "result"]
        return tabulate(lines, headers=headers, tablefmt="simple", disable_numparse=True)

    def summary(self) -> str:
        n_metric = sum(c.kind == "metric" for c in self.rows)
        n_fail = len(self.failures)
        matched = self.n_baseline - len(self.missing)
        verdict = "FAIL" if n_fail else "PASS"
        return (f"regress: {verdict}: {matched}/{self.n_baseline} baseline rows matched, "
                f"{n_metric} metric checks, {n_fail} failure(s), {len(self.missing)} missing "
                f"row(s), {len(self.extras)} extra row(s)")

    def render(self, only_failures: bool = False) -> str:
        """Diff table, FAIL/EXTRA lines and the summary line (what the CLI prints)."""
        parts = [self.format_table(only_failures=only_failures), ""]
        msgs = [c.message() for c in self.rows if not c.passed or c.kind == "extra"]
        if msgs:
            parts += [*msgs, ""]
        parts.append(self.summary())
        return "\n".join(parts)


# ---------------------------------------------------------------------------- formatting
def _pct(x: float) -> str:
    return f"{x * 100:g}"


def _pct_change(rel: float) -> str:
    if isinstance(rel, float) and math.isnan(rel):
        return ""
    if math.isinf(rel):
        return "+inf %" if rel > 0 else "-inf %"
    return f"{rel * 100:+.1f} %"


def _num(x: Any) -> str:
    if isinstance(x, int | float):
        return "nan" if math.isnan(x) else f"{x:.4g}"
    return str(x)


# ---------------------------------------------------------------------------- input
def read_table(path: str | Path, role: str = "table") -> pd.DataFrame:
    """Read a Table 2 CSV as text (no NA guessing); :func:`compare` parses the metrics.
    Raises :class:`RegressInputError` naming ``role`` and ``path``."""
    p = Path(path)
    if not p.exists():
        raise RegressInputError(f"{role} file '{p}' not found")
    if not p.is_file():
        raise RegressInputError(f"{role} file '{p}' is not a regular file")
    try:
        df = pd.read_csv(p, dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise RegressInputError(f"{role} file '{p}' is empty (no CSV header)") from None
    except (pd.errors.ParserError, UnicodeDecodeError, OSError, ValueError) as e:
        msg = " ".join(str(e).split())
        raise RegressInputError(f"{role} file '{p}' is not a readable CSV: {msg}") from None
    return df


def _canon_key(v: Any) -> str:
    """Key value as text; numbers canonicalised (``1``, ``1.0`` -> ``1.0``); a missing value
    (None, NaN, empty) -> ``""``. Text such as ``none`` (``disturbance=none``) is a value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    s = str(v).strip()
    if s == "":
        return ""
    try:
        f = float(s)
    except ValueError:
        return s
    return repr(f)


def _to_float(v: Any) -> float:
    if v is None:
        return math.nan
    if isinstance(v, int | float):  # bool is an int: fine
        return float(v)
    s = str(v).strip()
    if s.lower() in _NA_TEXT:
        return math.nan
    return float(s)  # ValueError: caller names file and column


def _prepare(df: pd.DataFrame, role: str, keys: Sequence[str], metrics: Sequence[str]
             ) -> tuple[dict[tuple[str, ...], dict[str, Any]], int]:
    """Our rows of ``df`` as ``{key: {"status": ..., metric: float}}`` (in file order)."""
    if "source" in df.columns:
        ours = df[df["source"].map(lambda s: str(s).strip()) == OURS]
    else:
        ours = df
    if len(ours) == 0:
        raise RegressInputError(f"{role} has no rows with source == '{OURS}' "
                                f"({len(df)} row(s) in all)")
    out: dict[tuple[str, ...], dict[str, Any]] = {}
    for idx, rec in ours.iterrows():
        key = tuple(_canon_key(rec[k]) for k in keys)
        if key in out:
            desc = ", ".join(f"{k}={v}" for k, v in zip(keys, key, strict=True))
            others = [c for c in df.columns
                      if c not in keys and c not in (*METRICS, *OPTIONAL_METRICS)
                      and c not in NON_KEY_COLUMNS]
            hint = f" (other columns: {', '.join(others)})" if others else ""
            raise RegressInputError(
                f"{role} has more than one '{OURS}' row for key {desc}; pass --keys with the "
                f"column(s) that tell them apart{hint}")
        vals: dict[str, Any] = {"status": str(rec["status"]).strip()}
        for m in metrics:
            try:
                vals[m] = _to_float(rec[m])
            except (TypeError, ValueError):
                raise RegressInputError(
                    f"{role}: column {m!r}, row {idx}: {rec[m]!r} is not a number") from None
        out[key] = vals
    return out, len(ours)


def default_keys(baseline: pd.DataFrame, table: pd.DataFrame,
                 metrics: Iterable[str] = ()) -> list[str]:
    """``controller`` plus every other column of both frames that is neither a metric (the
    known ones and ``metrics``) nor in :data:`NON_KEY_COLUMNS`; in the baseline's order."""
    skip = {*METRICS, *OPTIONAL_METRICS, *metrics, *NON_KEY_COLUMNS, "controller"}
    return ["controller", *(c for c in baseline.columns if c in table.columns and c not in skip)]


def resolve_tolerances(metrics: Sequence[str], rtol: float | None = None,
                       atol_pos_cm: float | None = None,
                       metric_tols: Mapping[str, float | tuple[float, float | None]] | None
                       = None) -> dict[str, Tolerance]:
    """Per-metric tolerance: :data:`DEFAULT_TOLERANCES` (unknown metric: ``RTOL_ERROR``, atol
    0), then ``rtol`` (all metrics), ``atol_pos_cm`` (pos_mean_cm, pos_max_cm), then
    ``metric_tols`` (``{name: rtol}`` or ``{name: (rtol, atol or None)}``)."""
    tols = {m: DEFAULT_TOLERANCES.get(m, Tolerance(RTOL_ERROR, 0.0)) for m in metrics}
    for m, t in tols.items():
        r = t.rtol if rtol is None else float(rtol)
        a = float(atol_pos_cm) if atol_pos_cm is not None and m in ("pos_mean_cm",
                                                                      "pos_max_cm") else t.atol
        tols[m] = Tolerance(r, a)
    for m, spec in (metric_tols or {}).items():
        if m not in tols:
            raise RegressInputError(f"--metric-tol {m}: not a compared metric "
                                    f"(compared: {', '.join(tols)})")
        r, a = (spec, None) if isinstance(spec, int | float) else spec
        tols[m] = Tolerance(float(r), tols[m].atol if a is None else float(a))
    for m, t in tols.items():
        if not (t.rtol >= 0 and t.atol >= 0):
            raise RegressInputError(f"tolerance of {m} must be >= 0 (rtol {t.rtol}, "
                                    f"atol {t.atol})")
    return tols


def _check_metric(key: tuple[str, ...], m: str, base: float, new: float, tol: Tolerance
                  ) -> Check:
    allowed = tol.allowed(base) if math.isfinite(base) else math.nan
    if math.isnan(base) and math.isnan(new):
        return Check(key, m, "metric", base, new, True, math.nan, math.nan, tol, allowed)
    if base == new:  # also +inf == +inf
        return Check(key, m, "metric", base, new, True, 0.0, 0.0, tol, allowed)
    absd = abs(new - base)
    if math.isnan(absd):  # NaN vs a number, or inf vs -inf
        return Check(key, m, "metric", base, new, False, absd, math.nan, tol, allowed)
    if base == 0:
        rel = math.copysign(math.inf, new - base)
    else:
        rel = (new - base) / abs(base)
    return Check(key, m, "metric", base, new, bool(absd <= allowed), absd, rel, tol, allowed)


# ---------------------------------------------------------------------------- API
def compare(baseline_df: pd.DataFrame, table_df: pd.DataFrame, *,
            rtol: float | None = None, atol_pos_cm: float | None = None,
            metric_tols: Mapping[str, float | tuple[float, float | None]] | None = None,
            metrics: Sequence[str] | None = None, keys: Sequence[str] | None = None,
            baseline_name: str = "baseline", table_name: str = "table") -> Report:
    """Compare our rows of ``table_df`` with those of ``baseline_df`` (see the module doc).

    ``metrics``: the metric columns (default :data:`METRICS`); ``keys``: the match columns
    (default :func:`default_keys`); tolerances as :func:`resolve_tolerances`. ``*_name`` name
    the inputs in error messages. Raises :class:`RegressInputError` on unusable input."""
    metrics = tuple(metrics) if metrics else (
        *METRICS, *(m for m in OPTIONAL_METRICS if m in baseline_df.columns))
    if len(set(metrics)) != len(metrics):
        raise RegressInputError(f"--metrics lists a metric twice: {', '.join(metrics)}")
    bname, tname = f"baseline '{baseline_name}'", f"table '{table_name}'"
    if keys:
        keys = tuple(keys)
        overlap = [k for k in keys if k in metrics or k == "status"]
        if overlap:
            raise RegressInputError(f"--keys: {', '.join(overlap)} cannot be a key "
                                    "(a compared metric or status)")
    for df, name in ((baseline_df, bname), (table_df, tname)):
        cols = set(df.columns)
        parts = []
        for what, need in (("key", keys or ("controller",)), ("status", ("status",)),
                           ("metric", metrics)):
            lacking = [c for c in dict.fromkeys(need) if c not in cols]
            if lacking:
                parts.append(f"{what} column(s) {', '.join(lacking)}")
        if parts:
            raise RegressInputError(
                f"{name} lacks {'; '.join(parts)} "
                f"(it has: {', '.join(map(str, df.columns)) or 'no columns'})")
    if not keys:
        keys = tuple(default_keys(baseline_df, table_df, metrics))
    plain = {m: t for m, t in (metric_tols or {}).items() if "/" not in m}
    per_ctrl_cli: dict[str, dict[str, Any]] = {}
    for m, t in (metric_tols or {}).items():
        if "/" in m:
            c, _, mm = m.partition("/")
            per_ctrl_cli.setdefault(c.strip(), {})[mm.strip()] = t
    tols = resolve_tolerances(metrics, rtol, atol_pos_cm, plain)
    ctrl_tols: dict[str, dict[str, Tolerance]] = {}
    if rtol is None:  # an explicit --rtol applies to every row
        for c, d in CONTROLLER_TOLERANCES.items():
            ctrl_tols[c] = {m: d.get(m, tols[m]) for m in metrics}
            for m in plain:  # a plain --metric-tol overrides the controller default too
                ctrl_tols[c][m] = tols[m]
            if atol_pos_cm is not None:  # so does --atol-pos-cm
                for m in ("pos_mean_cm", "pos_max_cm"):
                    if m in ctrl_tols[c] and m not in plain:
                        ctrl_tols[c][m] = Tolerance(ctrl_tols[c][m].rtol, float(atol_pos_cm))
    for c, d in per_ctrl_cli.items():
        start = ctrl_tols.get(c, tols)
        ctrl_tols[c] = resolve_tolerances(metrics, None, None, None) | dict(start)
        for m, spec in d.items():
            if m not in tols:
                raise RegressInputError(f"--metric-tol {c}/{m}: not a compared metric "
                                        f"(compared: {', '.join(tols)})")
            r, a = (spec, None) if isinstance(spec, int | float) else spec
            ctrl_tols[c][m] = Tolerance(float(r), ctrl_tols[c][m].atol if a is None
                                        else float(a))
    ci = keys.index("controller") if "controller" in keys else None
    base, n_base = _prepare(baseline_df, bname, keys, metrics)
    if "source" in table_df.columns and not (table_df["source"].map(
            lambda s: str(s).strip()) == OURS).any():
        new, n_new = {}, 0
    else:
        new, n_new = _prepare(table_df, tname, keys, metrics)

    report = Report(keys=keys, metrics=metrics, tolerances=tols, n_baseline=n_base,
                    n_table=n_new)
    for key, b in base.items():
        n = new.get(key)
        if n is None:
            report.rows.append(Check(key, "(row)", "missing", "present", "missing", False))
            continue
        report.rows.append(Check(key, "status", "status", b["status"] or "-", n["status"] or "-",
                                 b["status"] == n["status"]))
        row_tols = ctrl_tols.get(key[ci], tols) if ci is not None else tols
        for m in metrics:
            report.rows.append(_check_metric(key, m, b[m], n[m], row_tols[m]))
    for key in new:
        if key not in base:
            report.rows.append(Check(key, "(row)", "extra", "missing", "present", True))
    return report


# ---------------------------------------------------------------------------- CLI
def _parse_metric_tol(text: str) -> tuple[str, tuple[float, float | None]]:
    name, sep, val = text.partition("=")
    r, _, a = val.partition(":")
    try:
        if not (sep and name.strip() and r.strip()):
            raise ValueError
        return name.strip(), (float(r), float(a) if a.strip() else None)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected [CONTROLLER/]NAME=RTOL[:ATOL], e.g. pos_mean_cm=0.1 or "
            "smc/pos_mean_cm=0.5") from None


def _csv_list(text: str) -> list[str]:
    items = [s.strip() for s in text.split(",") if s.strip()]
    if not items:
        raise argparse.ArgumentTypeError("expected a comma-separated list of column names")
    return items


def _tolerance_epilog() -> str:
    rows = [[m, f"{t.rtol:g}", f"{t.atol:g}"] for m, t in DEFAULT_TOLERANCES.items()]
    return ("default tolerances (pass if |new - base| <= atol + rtol * |base|; NaN == NaN):\n"
            + tabulate(rows, headers=["metric", "rtol", "atol"], tablefmt="simple",
                       disable_numparse=True)
            + "\n\nA status change or a baseline row missing from the table always fails; a "
              "table row\nnot in the baseline is reported only. Exit: 0 pass, 1 fail, 2 "
              "unusable input.")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m benchmarks.regress",
        description="Compare a Table 2 CSV (benchmarks.aggregate's DIR/table2.csv) against a "
                    "baseline (benchmarks/baselines/table2.csv), metric by metric, with "
                    "explicit tolerances.",
        epilog=_tolerance_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--baseline", required=True, metavar="FILE", help="baseline table2.csv")
    p.add_argument("--table", required=True, metavar="FILE", help="new table2.csv")
    p.add_argument("--rtol", type=float, metavar="X",
                   help=f"relative tolerance of every metric (default {RTOL_ERROR:g} for "
                        f"pos_*/ori_*, {RTOL_ENERGY:g} for energy_*)")
    p.add_argument("--atol-pos-cm", type=float, metavar="X",
                   help=f"absolute tolerance of pos_mean_cm and pos_max_cm in cm (default "
                        f"{ATOL_POS_CM:g})")
    p.add_argument("--metric-tol", type=_parse_metric_tol, action="append", default=[],
                   metavar="NAME=RTOL[:ATOL]",
                   help="one metric's rtol (and atol); repeatable; wins over --rtol")
    p.add_argument("--metrics", type=_csv_list, metavar="a,b,...",
                   help=f"metrics to compare (default: {','.join(METRICS)})")
    p.add_argument("--keys", type=_csv_list, metavar="a,b,...",
                   help="match columns (default: controller plus every other non-metric column "
                        f"of both files except {', '.join(NON_KEY_COLUMNS)})")
    p.add_argument("--only-failures", action="store_true",
                   help="list only failed and extra checks in the diff table")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        base = read_table(args.baseline, "baseline")
        table = read_table(args.table, "table")
        report = compare(base, table, rtol=args.rtol, atol_pos_cm=args.atol_pos_cm,
                         metric_tols=dict(args.metric_tol), metrics=args.metrics,
                         keys=args.keys, baseline_name=str(args.baseline),
                         table_name=str(args.table))
    except RegressInputError as e:
        print(f"regress: error: {e}", file=sys.stderr)
        return 2
    print(f"regress: baseline {args.baseline} ({report.n_baseline} rows) vs table "
          f"{args.table} ({report.n_table} rows); keys: {', '.join(report.keys)}")
    print()
    print(report.render(only_failures=args.only_failures))
    return report.exit_code


if __name__ == "__main__":
    sys.exit(main())
