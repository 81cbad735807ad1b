"""The regression gate on vmsctl itself (``benchmarks.gate.regress``;
benchmarks/baselines/README.md).

The test runs the real Table 2 sweep through the Hydra CLI in its documented shortened variant
(``scenario=short``: 7 s instead of 20 s, the same 5 s transient, so a 2 s steady state),
with the joblib launcher, and gates its table against the committed baseline
``benchmarks/baselines/table2_short.csv`` with the default tolerances. The full-length sweep
has its own baseline (``table2.csv``) and its gate runs too (about 40 s on a quiet 2-core
machine). Regenerate either on purpose with ``python -m benchmarks.baseline`` (see
``benchmarks/baselines/README.md``).

Independently of any baseline, the paper's qualitative claims (Section 6) that hold on this
plant are asserted on the fresh sweep; the ones that do not are listed in the closing notes.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.sim.experiment import run_experiment

ROOT = Path(__file__).resolve().parent.parent
BASELINES = ROOT / "benchmarks" / "baselines"


def _sweep(out: Path, *extra: str) -> Path:
    cmd = [sys.executable, "-m", "benchmarks.run", "-m", "experiment=table2", *extra,
           "hydra/launcher=joblib", "quiet=true", f"hydra.sweep.dir={out}"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert (out / "table2.csv").is_file()
    return out


@pytest.fixture(scope="module")
def short_sweep(tmp_path_factory) -> Path:
    return _sweep(tmp_path_factory.mktemp("table2_short"), "scenario=short")


def _ours(sweep: Path) -> pd.DataFrame:
    df = pd.read_csv(sweep / "table2.csv")
    return df[df.source == "vmsctl"].set_index("controller")


def _job_metrics(sweep: Path) -> dict[str, dict]:
    out = {}
    for f in sweep.glob("*/metrics.json"):
        m = json.loads(f.read_text())
        out[m["controller"]] = m
    return out


def _regress(baseline: Path, table: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "benchmarks.regress", "--baseline", str(baseline),
         "--table", str(table)], cwd=ROOT, capture_output=True, text=True)


@pytest.mark.slow
def test_short_sweep_within_committed_baseline(short_sweep):
    r = _regress(BASELINES / "table2_short.csv", short_sweep / "table2.csv")
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr


@pytest.mark.slow
def test_gate_fails_on_a_perturbed_table(short_sweep, tmp_path):
    df = pd.read_csv(short_sweep / "table2.csv")
    sel = (df.source == "vmsctl") & (df.controller == "csma")
    df.loc[sel, "pos_mean_cm"] *= 1.10  # +10 %: beyond the 2 % of a continuous law
    bad = tmp_path / "perturbed.csv"
    df.to_csv(bad, index=False)
    r = _regress(BASELINES / "table2_short.csv", bad)
    assert r.returncode == 1
    assert "FAIL csma/paper/paper/short pos_mean_cm" in r.stdout  # keys: + scenario=short


@pytest.mark.slow
def test_gate_fails_on_a_slower_smc(short_sweep, tmp_path):
    """SMC's negative control: its steady-state error converging 50 % slower (pos_rate / 1.5,
    the time constant x 1.5) fails the gate (SMC's pos_rate rtol 10 %, measured round-off
    spread 5 %: benchmarks/baselines/README.md)."""
    df = pd.read_csv(short_sweep / "table2.csv")
    sel = (df.source == "vmsctl") & (df.controller == "smc")
    assert 2.5 < float(df.loc[sel, "pos_rate"].iloc[0]) < 3.5  # about K'_p = 3: sliding
    df.loc[sel, "pos_rate"] /= 1.5
    bad = tmp_path / "perturbed.csv"
    df.to_csv(bad, index=False)
    r = _regress(BASELINES / "table2_short.csv", bad)
    assert r.returncode == 1
    assert "FAIL smc/" in r.stdout and "pos_rate" in r.stdout


@pytest.mark.slow
def test_paper_orderings_hold(short_sweep):
    """The paper's claims that hold on this plant, on the fresh sweep (no baseline involved)."""
    t = _ours(short_sweep)
    assert set(t.index) == {"standard", "hydrodynamic", "smc", "csma"}
    assert (t.status == "ok").all(), t.status
    for robust in ("smc", "csma"):
        for plain in ("standard", "hydrodynamic"):
            # SMC and CSMA track far better than standard and hydrodynamic
            assert t.pos_mean_cm[robust] < 0.5 * t.pos_mean_cm[plain], (robust, plain)
            assert t.ori_mean[robust] < t.ori_mean[plain], (robust, plain)
    # SMC pays with energy (paper: about an order of magnitude; here >= 2x) ...
    for key in ("energy_thrusters", "energy_joints"):
        assert t[key]["smc"] > 2.0 * t[key]["csma"]
        assert t[key]["smc"] > 2.0 * t[key]["standard"]
    # ... and chatters; CSMA's continuous approximation removes the chattering
    m = _job_metrics(short_sweep)
    for key in ("chattering_thrusters", "chattering_joints"):
        assert m["smc"][key] > 10.0 * m["csma"][key]


def test_same_config_twice_is_bit_identical():
    """Determinism: SMC (the most round-off-sensitive law) twice, 1 s, callback mode."""
    runs = []
    for _ in range(2):
        c = ExperimentConf()
        c.quiet = True
        c.controller.name = "smc"
        c.scenario.duration, c.scenario.transient = 1.0, 0.5
        runs.append(run_experiment(c))
    a, b = runs
    skip = {"wall_time", "rtf", "first_step_s"}
    for k in a.metrics:
        if k in skip:
            continue
        va, vb = a.metrics[k], b.metrics[k]
        if isinstance(va, float) and np.isnan(va):
            assert np.isnan(vb), k
        else:
            assert va == vb, (k, va, vb)
    pd.testing.assert_frame_equal(a.timeseries, b.timeseries, check_exact=True)


#: every shipped plant besides the AIAUV: its short scenario and committed baseline
#: (``benchmarks/baselines/table2_<plant>_short.csv``; the gate of issue 12)
PLANT_GATES = {"uvms": "uvms_short", "space": "space_short"}


@pytest.mark.slow
@pytest.mark.parametrize("plant", sorted(PLANT_GATES))
def test_plant_short_sweep_within_committed_baseline(plant, tmp_path):
    """The Table 2 sweep of each new plant (its 4 s CI scenario, its own gain sets) gated
    against its baseline; every law ends with status ok and the paper's rows are absent (they
    describe the AIAUV's experiment only)."""
    sweep = _sweep(tmp_path / plant, f"plant={plant}", f"scenario={PLANT_GATES[plant]}")
    t = pd.read_csv(sweep / "table2.csv")
    assert set(t.source) == {"vmsctl"}
    assert (t.status == "ok").all(), t[["controller", "status", "message"]]
    r = _regress(BASELINES / f"table2_{plant}_short.csv", sweep / "table2.csv")
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr


@pytest.mark.slow
def test_full_sweep_within_committed_baseline(tmp_path):
    """The paper's 20 s Table 2 sweep gated against table2.csv on every run (issue 27: about
    40 s on a quiet 2-core machine through joblib; 367 s measured with the machine at load
    10-20)."""
    sweep = _sweep(tmp_path / "table2")
    r = _regress(BASELINES / "table2.csv", sweep / "table2.csv")
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr
