"""``python -m benchmarks.perf``: the report of :mod:`benchmarks.perf.measure`."""

import runpy

runpy.run_module("benchmarks.perf.measure", run_name="__main__", alter_sys=True)
