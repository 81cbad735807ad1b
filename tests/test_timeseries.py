"""vmsctl.sim.timeseries: the time series a job writes without pandas is byte for byte what
``pandas.DataFrame(rows).to_csv(index=False)`` gives (issue 17: no pandas in a job)."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from vmsctl.config import ExperimentConf
from vmsctl.sim.experiment import run_experiment
from vmsctl.sim.timeseries import TimeSeries


def _pandas_csv(rows):
    return pd.DataFrame(rows).to_csv(index=False)


def test_regular_rows_are_written_as_pandas_writes_them():
    rows = [{"t": k * 1e-3, "x": v, "n": k, "flag": k % 2 == 0, "tiny": 1e-300 * k,
             "big": 1.2345678901234567e20 * (k + 1)}
            for k, v in enumerate([0.1, -0.0, math.nan, math.inf, -math.inf, 1 / 3, 2.5e-5])]
    ts = TimeSeries(rows)
    assert ts._fast_csv() is not None  # the pandas-free writer ran
    assert ts.to_csv() == _pandas_csv(rows)


def test_floats_of_every_magnitude_are_written_as_pandas_writes_them():
    """The float writer (Python's repr) against pandas on 20000 doubles from random bit
    patterns (every exponent, subnormals, NaN payloads, infinities) and numbers near the
    positional/scientific switch."""
    import numpy as np

    bits = np.random.default_rng(17).integers(0, 2**63, 20000, dtype=np.uint64)
    bits[::2] |= np.uint64(1 << 63)  # negative half
    vals = bits.view(np.float64).tolist()
    vals += [1e16, 9999999999999998.0, 1e15, 1e-4, 1e-5, 5e-324, 1.7976931348623157e308,
             123456789012345678.0, -0.0]
    rows = [{"k": k, "x": v} for k, v in enumerate(vals)]
    ts = TimeSeries(rows)
    assert ts._fast_csv() is not None
    assert ts.to_csv() == _pandas_csv(rows)
    # one column: pandas writes a NaN as '""' (an empty line would be no row): pandas' own way
    lone = [{"x": v} for v in (1.0, math.nan)]
    assert TimeSeries(lone)._fast_csv() is None
    assert TimeSeries(lone).to_csv() == _pandas_csv(lone)


@pytest.mark.parametrize("rows", [
    [{"t": 0.0, "a": 1.0}, {"t": 1.0, "b": 2.0}],  # keys differ between rows
    [{"t": 0.0, "a": 1}, {"t": 1.0, "a": 2.5}],  # int and float in one column
    [{"t": 0.0, "a": True}, {"t": 1.0, "a": 0.5}],  # bool and float
    [{"t": 0.0, "a,b": 1.0}],  # a name that needs quotes
    [{"t": 0.0, "a": None}],
])
def test_irregular_rows_go_through_pandas(rows):
    ts = TimeSeries(rows)
    assert ts._fast_csv() is None
    assert ts.to_csv() == _pandas_csv(rows)


def _conf(**sim):
    c = ExperimentConf()
    c.quiet = True
    c.scenario.duration = 0.3
    c.scenario.transient = 0.1
    for k, v in sim.items():
        setattr(c.sim, k, v)
    return c


@pytest.mark.parametrize("sim", [{}, {"compiled": False}, {"control": "sampled"}])
def test_a_run_writes_what_pandas_writes(sim):
    """The recorder's own rows (compiled and Python callback, sampled mode): the fast writer
    runs and gives pandas' bytes; ``timeseries`` is still the DataFrame of the rows."""
    r = run_experiment(_conf(**sim))
    assert r.series._fast_csv() is not None
    assert r.series.to_csv() == _pandas_csv(r.series.rows)
    assert isinstance(r.timeseries, pd.DataFrame) and len(r.timeseries) == len(r.series)
    assert list(r.timeseries.columns) == list(r.series.rows[0])
