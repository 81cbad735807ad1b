"""The regression gate for the baselines (experiment=baselines restricted to the new laws).

Runs the real sweep through the Hydra CLI (joblib launcher) on a CI-short variant of the
paper's scenario (1.5 s, steady state after 1 s: enough to catch a change in the laws, the
state integration or the allocation; the full comparison is the README's 20 s run) and gates
its table against ``benchmarks/baselines/baselines_short.csv`` with the default tolerances.
The paper's Table 2 gate (tests/test_gate.py) is unchanged. Regenerate on purpose with

    python -m benchmarks.run -m experiment=baselines \\
        controller=sta,gsta,osc,osc_successive,tpik \\
        scenario=short scenario.duration=1.5 scenario.transient=1.0 hydra.sweep.dir=DIR
    python -m benchmarks.baseline DIR --name baselines_short
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from figcheck import png_colours

ROOT = Path(__file__).resolve().parent.parent
BASELINE = ROOT / "benchmarks" / "baselines" / "baselines_short.csv"
LAWS = "sta,gsta,osc,osc_successive,tpik"
CI_SCENARIO = ("scenario=short", "scenario.duration=1.5", "scenario.transient=1.0")


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("baselines_short")
    cmd = [sys.executable, "-m", "benchmarks.run", "-m", "experiment=baselines",
           f"controller={LAWS}", *CI_SCENARIO, "hydra/launcher=joblib",
           "quiet=true", f"hydra.sweep.dir={out}"]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out


@pytest.mark.slow
def test_baselines_sweep_within_committed_baseline(sweep):
    r = subprocess.run([sys.executable, "-m", "benchmarks.regress", "--baseline", str(BASELINE),
                        "--table", str(sweep / "table2.csv")], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr


@pytest.mark.slow
def test_baselines_comparison_files_and_rows(sweep):
    df = pd.read_csv(sweep / "baselines.csv")
    assert list(df.controller) == LAWS.split(",")
    assert (df.status == "ok").all()
    for col in ("rms_ee_pos_cm", "tv_thrusters", "time_saturated", "energy_thrusters",
                "eval_us"):
        assert df[col].notna().all(), col
    # the RMS of the recorded ee errors lies between their mean and their max (1 % slack:
    # every 10th step against every step)
    assert (df.rms_ee_pos_cm >= 0.99 * df.pos_mean_cm).all()
    assert (df.rms_ee_pos_cm <= 1.01 * df.pos_max_cm).all()
    assert (df.tv_thrusters > 0).all() and df.time_saturated.between(0, 1).all()
    assert (df.eval_us > 0).all()
    t2 = pd.read_csv(sweep / "table2.csv").set_index("controller")
    for law, e in zip(df.controller, df.energy_thrusters, strict=True):
        assert e == t2.loc[law, "energy_thrusters"], law  # the same run's number
    md = (sweep / "baselines.md").read_text()
    assert all(f"| {law}" in md for law in df.controller)
    png_colours(sweep / "error_energy.png", [f"C{i}" for i in range(len(df))], min_pixels=20)
