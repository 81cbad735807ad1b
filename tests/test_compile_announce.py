"""A first compile is announced and kept out of the run's timings (issue 27, item 8):
:mod:`vmsctl.kernels.compiling` on numba's event API, and the loop's ``rtf``."""

from __future__ import annotations

import time

import numba
import pytest

from vmsctl.kernels import compiling, fused
from vmsctl.sim.loop import _rtf


def _fresh_kernel():
    """A new numba function (not cached: compiled at its first call, in well under 1 s)."""

    @numba.njit(cache=False)
    def twice(x):
        return 2.0 * x

    return twice


def test_a_compile_inside_announcing_prints_one_line_first(capsys):
    f = _fresh_kernel()
    with compiling.announcing("the controller kernels", "stage:hierarchy"):
        assert f(1.5) == 3.0
        assert f(2.0) == 4.0  # compiled already: nothing more
    err = capsys.readouterr().err.strip().splitlines()
    n = compiling.FIRST_COMPILE_S.get("stage:hierarchy", 60.0)
    assert err == [f"vmsctl: compiling the controller kernels once, about {n:.0f} s; later "
                   "runs load them from the cache"]
    with compiling.announcing("the controller kernels", "stage:hierarchy"):
        f(3.0)  # no compile: no line
    g = _fresh_kernel()
    g(1.0)  # a compile outside any announcing block: no line either
    assert capsys.readouterr().err == ""


def test_quiet_announcing_prints_nothing(capsys):
    with compiling.announcing("the decomposition kernel", "decompose_kernel", quiet=True):
        _fresh_kernel()(1.0)
    assert capsys.readouterr().err == ""


def test_compile_seconds_count_a_compile_and_not_a_call():
    f = _fresh_kernel()
    before = compiling.seconds()
    t0 = time.perf_counter()
    f(1.0)
    spent = time.perf_counter() - t0
    mid = compiling.seconds()
    assert 0.5 * spent <= mid - before <= spent + 1e-3
    for _ in range(100):
        f(1.0)  # compiled: the lock is not taken
    assert compiling.seconds() == mid


def test_rtf_leaves_out_compile_time_after_the_first_step():
    # 10 s simulated after step 0 in 20 s of wall time, 10 s of which compiled: rtf 1
    first = (1.0, 0.001, 5.0)  # (perf_counter, sim time, compile seconds) at step 0's end
    assert _rtf(10.001, 21.0, first, 21.0, compiled_s=15.0) == pytest.approx(1.0)
    assert _rtf(10.001, 21.0, first, 21.0, compiled_s=5.0) == pytest.approx(0.5)
    assert _rtf(0.001, 1.0, None, 1.0) == pytest.approx(0.001)  # no later step


@pytest.mark.parametrize("switches, name", [
    ((False, False, False), "hierarchy"), ((False, True, False), "continuous"),
    ((True, True, True), "taskspace"), ((False, False, True), "python_law"),
    ((False, True, True), "python_law_continuous")])
def test_each_variant_has_its_own_compiled_evaluation(switches, name):
    assert fused.variant(*switches) == name
    assert fused.VARIANTS[name] == (name == "taskspace", "continuous" in name,
                                    "python_law" in name)
    # the switches are the closure's constants: numba's cache keys the variant on them
    fn = getattr(fused, f"fused_{name}").py_func
    consts = dict(zip(fn.__code__.co_freevars, (c.cell_contents for c in fn.__closure__),
                      strict=True))
    assert (consts["taskspace"], consts["continuous"], consts["python_law"]) \
        == fused.VARIANTS[name]
