"""The gate can see SMC (issue 18, item 9): ``pos_rate``, the decay rate of the steady-state
end-effector position error, is stable under round-off where the error's level is not (see
``benchmarks/baselines/README.md`` and the comment above ``RTOL_RATE_SMC`` in
``benchmarks/gate/regress.py`` for the measurement). Against the committed baseline, without a
sweep: a table whose SMC row converges 50 % slower (time constant x 1.5, rate / 1.5) or 20 %
slower fails the gate; one within the measured round-off spread (rate -3 %) passes. The
sweep-based negative control is in ``tests/test_gate.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks.gate import regress
from vmsctl.sim.recorder import _decay_rate, compute_metrics

BASELINES = Path(__file__).resolve().parent.parent / "benchmarks" / "baselines"


def test_decay_rate_of_an_exponential():
    t = np.linspace(5.0, 7.0, 2001)
    assert _decay_rate(t, 0.03 * np.exp(-3.0 * (t - 5.0))) == pytest.approx(3.0, rel=1e-12)
    assert _decay_rate(t, 0.03 * np.exp(0.5 * t)) == pytest.approx(-0.5, rel=1e-12)
    assert math.isnan(_decay_rate(t[:1], np.ones(1)))
    assert math.isnan(_decay_rate(t, np.full_like(t, np.nan)))
    # compute_metrics: over the steady state only (the transient's level does not enter)
    e = np.where(t < 6.0, 5.0, 0.01 * np.exp(-2.0 * (t - 6.0)))
    m = compute_metrics(t, e, e, np.zeros((len(t), 2)), [0], [1],
                        (np.full(2, -1.0), np.full(2, 1.0)), 1e-3, 6.0, "ok")
    assert m["pos_rate"] == pytest.approx(2.0, rel=1e-9)


def _gate(table: pd.DataFrame, tmp_path: Path) -> int:
    f = tmp_path / "table.csv"
    table.to_csv(f, index=False)
    return regress.main(["--baseline", str(BASELINES / "table2_short.csv"), "--table", str(f)])


@pytest.mark.parametrize("slower, fails", [(1.5, True), (1.2, True), (1.03, False)])
def test_gate_sees_a_slower_smc(tmp_path, capsys, slower, fails):
    base = pd.read_csv(BASELINES / "table2_short.csv", keep_default_na=False,
                       na_values=[""])
    assert "pos_rate" in base.columns
    smc = (base.source == "vmsctl") & (base.controller == "smc")
    assert 2.5 < float(base.loc[smc, "pos_rate"].iloc[0]) < 3.5  # about K'_p = 3 (sliding)
    table = base.copy()
    table.loc[smc, "pos_rate"] /= slower
    code = _gate(table, tmp_path)
    out = capsys.readouterr().out
    assert code == (1 if fails else 0), out
    assert ("FAIL smc/" in out and "pos_rate" in out) == fails


@pytest.mark.parametrize("law", ["smc", "csma"])
def test_half_again_the_position_mean_fails(tmp_path, capsys, law):
    """+50 % on a law's pos_mean_cm fails the gate, SMC's too (issue 27: its tolerance is
    twice its spread across BLAS kernels, 0.083 %, no longer rtol 1.0)."""
    base = pd.read_csv(BASELINES / "table2_short.csv", keep_default_na=False,
                       na_values=[""])
    table = base.copy()
    table.loc[(base.source == "vmsctl") & (base.controller == law), "pos_mean_cm"] *= 1.5
    assert _gate(table, tmp_path) == 1
    assert f"FAIL {law}/" in capsys.readouterr().out
