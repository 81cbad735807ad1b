"""One check shared by the tests that compare two runs of the same experiment (the compiled
callback against the Python one, with and without sensing): everything but the timing keys
equal, bit for bit."""

from __future__ import annotations

import numpy as np

#: metrics that differ between two equal runs (timing, and which callback ran)
VOLATILE = {"wall_time", "rtf", "first_step_s", "callback"}


def assert_same_run(a, b):
    """Status, message, every metric and the time series equal, bit for bit."""
    assert a.status == b.status and a.message == b.message
    for k, v in a.metrics.items():
        if k in VOLATILE:
            continue
        w = b.metrics[k]
        if isinstance(v, float) and np.isnan(v):
            assert np.isnan(w), k
        else:
            assert v == w, k
    assert list(a.timeseries.columns) == list(b.timeseries.columns)
    np.testing.assert_array_equal(a.timeseries.to_numpy(), b.timeseries.to_numpy())
