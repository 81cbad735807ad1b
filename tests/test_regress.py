"""``benchmarks.gate.regress``: Table 2 against a baseline, per-metric tolerances, exit codes.

Synthetic tables in :mod:`benchmarks.sweep.aggregate`'s CSV layout (paper rows included, which
regress must ignore). Exit codes are checked through the real CLI
(``python -m benchmarks.regress`` in a subprocess, cwd = repo root)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from benchmarks.gate import regress
from benchmarks.gate.regress import (
    DEFAULT_TOLERANCES,
    METRICS,
    RegressInputError,
    Tolerance,
    compare,
    read_table,
)

REPO = Path(__file__).resolve().parent.parent

COLUMNS = ["source", "controller", "equation", "model_error", "disturbance", "status",
           *METRICS, "job", "message"]

#: our rows: law -> (status, metrics)
OURS = {
    "standard": ("ok", (1.21, 1.32, 0.55, 1.01e-2, 1.07e-2, 4.0e-4, 950.0, 120.0)),
    "hydrodynamic": ("ok", (1.18, 1.29, 0.70, 1.00e-2, 1.06e-2, 3.7e-4, 940.0, 118.0)),
    "smc": ("diverged", (math.nan,) * 8),
    "csma": ("ok", (0.0712, 0.150, 0.140, 1.3e-3, 1.6e-3, 1.25e-4, 9500.0, 1450.0)),
}
PAPER = {
    "standard": (1.56, 1.65, 0.60, 1.03e-2, 1.09e-2, 4.16e-4),
    "hydrodynamic": (1.50, 1.61, 0.78, 1.03e-2, 1.08e-2, 3.81e-4),
    "smc": (0.07, 0.16, 0.15, 0.13e-2, 0.16e-2, 1.25e-4),
    "csma": (0.24, 0.30, 0.23, 0.16e-2, 0.18e-2, 0.86e-4),
}
EQ = {"standard": "(12)", "hydrodynamic": "(13)", "smc": "(14)", "csma": "(16)"}


def make_table(job_prefix: str = "/runs/a") -> pd.DataFrame:
    rows = []
    for i, (law, (status, vals)) in enumerate(OURS.items()):
        rows.append({"source": "vmsctl", "controller": law, "equation": EQ[law],
                     "model_error": "paper", "disturbance": "paper", "status": status,
                     **dict(zip(METRICS, vals, strict=True)),
                     "job": f"{job_prefix}/{i}",
                     "message": "non-finite state" if status != "ok" else ""})
        rows.append({"source": "paper", "controller": law, "equation": EQ[law],
                     "model_error": "paper", "disturbance": "paper", "status": "reported",
                     **dict(zip(METRICS[:6], PAPER[law], strict=True)),
                     "energy_thrusters": math.nan, "energy_joints": math.nan,
                     "job": "", "message": "Dyrhaug et al. (2023), Table 2"})
    return pd.DataFrame(rows, columns=COLUMNS)


def set_value(df: pd.DataFrame, law: str, col: str, value, source: str = "vmsctl"):
    mask = (df["controller"] == law) & (df["source"] == source)
    assert mask.sum() == 1
    if col in METRICS:
        df[col] = df[col].astype(float)
    df.loc[mask, col] = value
    return df


def write(df: pd.DataFrame, path: Path) -> Path:
    df.to_csv(path, index=False)
    return path


def run_cli(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks.regress", *map(str, args)],
                          cwd=REPO, capture_output=True, text=True, timeout=120)


@pytest.fixture
def cli(capsys):
    """In-process ``regress.main``: returns a CompletedProcess-like (returncode, stdout,
    stderr); faster than a subprocess, used where the exit code is not the point."""

    def run(*args: str | Path) -> subprocess.CompletedProcess:
        rc = regress.main([str(a) for a in args])
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(args, rc, out, err)

    return run


@pytest.fixture
def files(tmp_path):
    """(baseline path, function writing a new table and returning its path)."""
    base = write(make_table("/runs/base"), tmp_path / "baseline.csv")

    def new(df: pd.DataFrame | None = None, name: str = "table2.csv") -> Path:
        return write(make_table("/runs/new") if df is None else df, tmp_path / name)

    return base, new


# ---------------------------------------------------------------------------- CLI exit codes
def test_identical_tables_pass(files):
    base, new = files
    r = run_cli("--baseline", base, "--table", new())  # job paths differ: not a key
    assert r.returncode == 0, r.stdout + r.stderr
    assert "FAIL" not in r.stdout
    assert "keys: controller, model_error, disturbance" in r.stdout
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("regress: PASS") and "4/4 baseline rows matched" in last
    # paper rows ignored: 4 of our rows x 8 metrics
    assert "32 metric checks" in last


def test_same_file_passes(files):
    base, _ = files
    assert run_cli("--baseline", base, "--table", base).returncode == 0


def test_perturbed_metric_beyond_tolerance_fails(files):
    base, new = files
    df = set_value(make_table(), "csma", "pos_mean_cm", 0.0900)
    r = run_cli("--baseline", base, "--table", new(df))
    assert r.returncode == 1, r.stdout + r.stderr
    fails = [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert fails == ["FAIL csma/paper/paper pos_mean_cm: 0.0712 -> 0.09 "
                     "(+26.4 %, tol 1e-07 % + 1e-09 = 1.071e-09)"]
    assert r.stdout.strip().splitlines()[-1].startswith("regress: FAIL")
    assert r.stderr == ""


def test_perturbed_metric_within_tolerance_passes(files):
    base, new = files
    df = make_table()
    set_value(df, "csma", "pos_mean_cm", 0.0712 * (1 + 5e-10))  # < CSMA's 1e-9
    set_value(df, "standard", "energy_thrusters", 950.0 * 0.995)  # -0.5 % < 0.78 %
    set_value(df, "hydrodynamic", "ori_std", 3.7e-4 * (1 + 5e-5))  # < 9.4e-5
    r = run_cli("--baseline", base, "--table", new(df))
    assert r.returncode == 0, r.stdout


def test_absolute_floor_covers_tiny_values(files, cli):
    """A metric near zero: rel diff huge, abs diff under the floor -> pass."""
    base_df = set_value(make_table(), "csma", "ori_std", 0.0)
    tmp = files[0].parent
    base = write(base_df, tmp / "b.csv")
    new = write(set_value(make_table(), "csma", "ori_std", 5e-13), tmp / "n.csv")
    r = cli("--baseline", base, "--table", new)
    assert r.returncode == 0, r.stdout


def test_status_change_fails(files):
    base, new = files
    df = set_value(make_table(), "csma", "status", "diverged")
    for m in METRICS:
        set_value(df, "csma", m, math.nan)
    r = run_cli("--baseline", base, "--table", new(df))
    assert r.returncode == 1
    assert "FAIL csma/paper/paper status: ok -> diverged" in r.stdout


def test_status_change_with_equal_metrics_still_fails(files):
    base, new = files
    df = set_value(make_table(), "standard", "status", "failed")
    r = run_cli("--baseline", base, "--table", new(df))
    assert r.returncode == 1
    fails = [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert fails == ["FAIL standard/paper/paper status: ok -> failed"]


def test_nan_equals_nan(files):
    """csma diverged in both (NaN metrics): equal, not a failure."""
    base, new = files
    rep = compare(read_table(base), read_table(new()))
    csma = [c for c in rep.rows if c.key[0] == "csma" and c.kind == "metric"]
    assert len(csma) == 8 and all(c.passed for c in csma)
    assert rep.exit_code == 0


def test_nan_vs_number_fails(files, cli):
    base, new = files
    df = set_value(make_table(), "csma", "ori_max", math.nan)
    r = cli("--baseline", base, "--table", new(df))
    assert r.returncode == 1
    assert "FAIL csma/paper/paper ori_max: 0.0016 -> nan" in r.stdout


def test_missing_baseline_row_fails(files):
    base, new = files
    df = make_table()
    df = df[~((df.controller == "hydrodynamic") & (df.source == "vmsctl"))]
    r = run_cli("--baseline", base, "--table", new(df))
    assert r.returncode == 1
    assert "FAIL hydrodynamic/paper/paper: baseline row missing from the table" in r.stdout
    assert "1 missing row(s)" in r.stdout


def test_extra_row_reported_not_failure(files, cli):
    base, new = files
    df = make_table()
    extra = df[(df.controller == "csma") & (df.source == "vmsctl")].copy()
    extra["disturbance"] = "current"
    df = pd.concat([df, extra], ignore_index=True)
    r = cli("--baseline", base, "--table", new(df))
    assert r.returncode == 0, r.stdout
    assert "EXTRA csma/paper/current" in r.stdout
    assert "1 extra row(s)" in r.stdout


def test_paper_rows_ignored(files, cli):
    base, new = files
    df = set_value(make_table(), "csma", "pos_mean_cm", 99.0, source="paper")
    assert cli("--baseline", base, "--table", new(df)).returncode == 0


def test_missing_file_exit_2(files, tmp_path):
    base, new = files
    missing = tmp_path / "nope.csv"
    for args in (("--baseline", missing, "--table", new()),
                 ("--baseline", base, "--table", missing)):
        r = run_cli(*args)
        assert r.returncode == 2
        err = r.stderr.strip().splitlines()
        assert len(err) == 1 and str(missing) in err[0] and "not found" in err[0]
        assert r.stdout == ""


def test_unreadable_csv_exit_2(files, tmp_path):
    base, _ = files
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    r = run_cli("--baseline", base, "--table", empty)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and str(empty) in r.stderr

    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81garbage\x00\n\x9c")
    r = run_cli("--baseline", base, "--table", binary)
    assert r.returncode == 2 and str(binary) in r.stderr


@pytest.mark.parametrize("column, what", [("pos_max_cm", "metric"), ("controller", "key"),
                                          ("status", "status")])
def test_missing_column_exit_2(files, column, what):
    base, new = files
    r = run_cli("--baseline", base, "--table", new(make_table().drop(columns=[column])))
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1
    assert "table2.csv" in err[0] and f"{what} column(s) {column}" in err[0]


def test_missing_explicit_key_exit_2(files):
    base, new = files
    r = run_cli("--baseline", base, "--table", new(), "--keys", "controller,seed")
    assert r.returncode == 2
    assert "baseline" in r.stderr and "key column(s) seed" in r.stderr


def test_non_numeric_metric_exit_2(files, cli):
    base, new = files
    df = make_table().astype({"pos_std_mm": object})
    df.loc[0, "pos_std_mm"] = "abc"
    r = cli("--baseline", base, "--table", new(df))
    assert r.returncode == 2 and "'pos_std_mm'" in r.stderr and "not a number" in r.stderr


def test_duplicate_keys_exit_2(files, cli):
    """Two jobs differing only in a column excluded from the keys: ambiguous."""
    base, new = files
    df = make_table()
    dup = df[(df.controller == "csma") & (df.source == "vmsctl")]
    r = cli("--baseline", base, "--table", new(pd.concat([df, dup])))
    assert r.returncode == 2 and "more than one" in r.stderr


def test_bad_metric_tol_syntax_exit_2(files):
    base, new = files
    r = run_cli("--baseline", base, "--table", new(), "--metric-tol", "pos_mean_cm")
    assert r.returncode == 2 and "NAME=RTOL" in r.stderr


def test_help_documents_defaults():
    r = run_cli("--help")
    assert r.returncode == 0
    for m in METRICS:
        assert m in r.stdout
    assert "atol + rtol * |base|" in r.stdout
    assert "1e-12" in r.stdout  # ATOL_ORI


# ---------------------------------------------------------------------------- tolerances
def test_metric_tol_override(files, cli):
    base, new = files
    df = set_value(make_table(), "csma", "pos_mean_cm", 0.0900)  # +26.4 %
    path = new(df)
    assert run_cli("--baseline", base, "--table", path,
                   "--metric-tol", "pos_mean_cm=0.3").returncode == 0
    # an override of another metric does not loosen pos_mean_cm
    assert cli("--baseline", base, "--table", path,
                   "--metric-tol", "pos_max_cm=0.3").returncode == 1
    # --metric-tol wins over --rtol
    r = cli("--baseline", base, "--table", path, "--rtol", "0.5",
                "--metric-tol", "pos_mean_cm=0.0:0.001")
    assert r.returncode == 1 and "tol 0 % + 0.001" in r.stdout


def test_metric_tol_tightens(files, cli):
    base, new = files
    df = set_value(make_table(), "standard", "energy_joints", 120.0 * 1.0005)  # +0.05 %
    path = new(df)
    assert cli("--baseline", base, "--table", path).returncode == 0  # standard's 0.068 %
    r = cli("--baseline", base, "--table", path, "--metric-tol", "energy_joints=0.0001:0")
    assert r.returncode == 1 and "FAIL standard/paper/paper energy_joints" in r.stdout


def test_rtol_and_atol_pos_cm(files, cli):
    base, new = files
    df = set_value(make_table(), "csma", "pos_mean_cm", 0.0900)
    path = new(df)
    assert cli("--baseline", base, "--table", path, "--rtol", "0.3").returncode == 0
    assert cli("--baseline", base, "--table", path, "--atol-pos-cm", "0.02").returncode == 0
    assert cli("--baseline", base, "--table", path, "--atol-pos-cm", "0.01").returncode == 1


def test_metrics_subset(files, cli):
    base, new = files
    df = set_value(make_table(), "csma", "pos_mean_cm", 0.0900).drop(columns=["energy_joints"])
    path = new(df)
    r = cli("--baseline", base, "--table", path, "--metrics", "pos_max_cm,ori_mean")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "8 metric checks" in r.stdout  # 4 rows x 2 metrics


def test_resolve_tolerances_defaults():
    tols = regress.resolve_tolerances((*METRICS, *regress.OPTIONAL_METRICS))
    assert tols == DEFAULT_TOLERANCES
    # a law not measured: twice the largest spread of the continuous laws (regress.py)
    assert tols["pos_rate"] == Tolerance(0.0052, 1e-9)
    assert tols["pos_mean_cm"] == Tolerance(0.0011, 1e-9)
    assert tols["pos_std_mm"] == Tolerance(0.0011, 1e-9)
    assert tols["ori_max"] == Tolerance(0.0011, 1e-12)
    assert tols["energy_thrusters"] == Tolerance(0.013, 1e-9)
    t = regress.resolve_tolerances(METRICS, rtol=0.1, atol_pos_cm=0.01,
                                   metric_tols={"ori_std": 0.2, "energy_joints": (0.0, 3.0)})
    assert t["pos_mean_cm"] == Tolerance(0.1, 0.01) and t["pos_max_cm"] == Tolerance(0.1, 0.01)
    assert t["pos_std_mm"] == Tolerance(0.1, 1e-9)
    assert t["ori_std"] == Tolerance(0.2, 1e-12)
    assert t["energy_joints"] == Tolerance(0.0, 3.0)
    with pytest.raises(RegressInputError, match="not a compared metric"):
        regress.resolve_tolerances(METRICS, metric_tols={"bogus": 0.1})


def test_tolerance_boundary_inclusive():
    """|new - base| == atol + rtol |base| passes (exactly representable numbers)."""
    tol = Tolerance(rtol=0.5, atol=0.25)
    c = regress._check_metric(("x",), "m", 2.0, 3.25, tol)
    assert c.passed and c.abs_diff == 1.25 and c.allowed == 1.25
    assert not regress._check_metric(("x",), "m", 2.0, 3.5, tol).passed


# ---------------------------------------------------------------------------- API, keys
def test_compare_api_on_dataframes():
    """compare() takes in-memory frames with native dtypes (numbers, NaN) too."""
    base = make_table()
    new = set_value(make_table(), "hydrodynamic", "pos_max_cm", 2.0)
    rep = compare(base, new)
    assert rep.exit_code == 1
    assert [(f.key, f.check) for f in rep.failures] == [
        (("hydrodynamic", "paper", "paper"), "pos_max_cm")]
    assert rep.keys == ("controller", "model_error", "disturbance")
    assert compare(base, make_table()).exit_code == 0


def test_default_keys_include_extra_swept_column(tmp_path, cli):
    """A further swept key (aggregate puts it after ``disturbance``) joins the keys."""
    def table(kps):
        rows = []
        for kp in kps:
            df = make_table()
            df.insert(5, "controller.kp", kp)
            rows.append(df)
        return pd.concat(rows, ignore_index=True)

    base = write(table(["1.0", "2.0"]), tmp_path / "b.csv")
    new_df = table(["1", "2"])  # numbers canonicalised: 1 == 1.0
    set_value_kp = (new_df.controller == "csma") & (new_df.source == "vmsctl") & (
        new_df["controller.kp"] == "2")
    new_df.loc[set_value_kp, "pos_mean_cm"] = 0.2
    new = write(new_df, tmp_path / "n.csv")
    r = cli("--baseline", base, "--table", new)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "keys: controller, model_error, disturbance, controller.kp" in r.stdout
    assert [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")] == [
        "FAIL csma/paper/paper/2.0 pos_mean_cm: 0.0712 -> 0.2 (+180.9 %, tol 1e-07 % + 1e-09 = "
        "1.071e-09)"]
    # with only the controller as key the rows are ambiguous
    assert cli("--baseline", base, "--table", new, "--keys", "controller").returncode == 2


def test_table_without_source_column(files, cli):
    base, new = files
    df = make_table()
    df = df[df.source == "vmsctl"].drop(columns=["source"])
    assert cli("--baseline", base, "--table", new(df)).returncode == 0


# ---------------------------------------------------------------------------- pinned report
def test_report_table_regression(dataframe_regression):
    """Pin the full report of one fixed comparison (a pass within tolerance, a fail beyond,
    NaN vs number, a status change, a missing and an extra row)."""
    base = make_table()
    new = make_table()
    set_value(new, "standard", "pos_mean_cm", 1.21 * (1 + 1e-5))  # +1e-3 %: pass
    set_value(new, "standard", "energy_joints", 140.0)  # +16.7 %: fail
    set_value(new, "csma", "pos_mean_cm", 0.0900)  # fail
    set_value(new, "csma", "ori_std", math.nan)  # NaN vs number: fail
    set_value(new, "smc", "status", "failed")  # status change (metrics NaN in both)
    new = new[~((new.controller == "hydrodynamic") & (new.source == "vmsctl"))]  # missing
    extra = new[(new.controller == "csma") & (new.source == "vmsctl")].assign(disturbance="none")
    new = pd.concat([new, extra], ignore_index=True)  # extra row
    rep = compare(base, new)
    assert rep.exit_code == 1
    df = rep.to_frame()
    df["baseline"] = df["baseline"].map(str)
    df["new"] = df["new"].map(str)
    dataframe_regression.check(df, default_tolerance={"rtol": 1e-12, "atol": 1e-15})
    assert [f.message() for f in rep.failures] == [
        "FAIL standard/paper/paper energy_joints: 120 -> 140 (+16.7 %, tol 0.068 % + 1e-09 = "
        "0.0816)",
        "FAIL hydrodynamic/paper/paper: baseline row missing from the table",
        "FAIL smc/paper/paper status: diverged -> failed",
        "FAIL csma/paper/paper pos_mean_cm: 0.0712 -> 0.09 (+26.4 %, tol 1e-07 % + 1e-09 = "
        "1.071e-09)",
        "FAIL csma/paper/paper ori_std: 0.000125 -> nan (tol 1e-07 % + 1e-12 = 1.125e-12)",
    ]
    # ``none`` is a config value (disturbance=none), not a missing value
    assert [e.message() for e in rep.extras] == [
        "EXTRA csma/paper/none: row in the table, not in the baseline (not a failure)"]


def test_each_law_has_its_measured_tolerance():
    """Every law's rows get twice its measured spread (regress.MEASURED_SPREAD): SMC's level
    moved 0.083 % across BLAS kernels, so +50 % on its pos_mean fails, and so does +50 % on
    CSMA's (1e-9); a change inside SMC's spread passes."""
    from benchmarks.gate.regress import CONTROLLER_TOLERANCES, MEASURED_SPREAD, compare

    base = make_table()
    base.loc[base.controller == "smc", "status"] = "ok"
    base.loc[(base.source == "vmsctl") & (base.controller == "smc"), "pos_mean_cm"] = 0.9
    rtol = CONTROLLER_TOLERANCES["smc"]["pos_mean_cm"].rtol  # 2 x spread, 2 digits
    assert rtol == pytest.approx(2 * MEASURED_SPREAD["smc"]["pos_mean_cm"], rel=0.05)
    assert rtol == 1.7e-3
    for law, start in (("smc", 0.9), ("csma", 0.0712)):
        new = base.copy()
        new.loc[(new.source == "vmsctl") & (new.controller == law), "pos_mean_cm"] = 1.5 * start
        rep = compare(base, new)
        assert rep.exit_code == 1 and [f.key[0] for f in rep.failures] == [law]
    inside = base.copy()
    inside.loc[(inside.source == "vmsctl") & (inside.controller == "smc"), "pos_mean_cm"] = \
        0.9 * (1 + 5e-4)  # the measured spread itself
    assert compare(base, inside).exit_code == 0
    # an SMC-only override through --metric-tol CONTROLLER/NAME
    assert compare(base, inside, metric_tols={"smc/pos_mean_cm": 1e-5}).exit_code == 1
    # an explicit --rtol applies to every controller, SMC included
    assert compare(base, inside, rtol=1e-5).exit_code == 1
    assert compare(base, inside, rtol=1e-3).exit_code == 0  # 5e-4 < 1e-3
