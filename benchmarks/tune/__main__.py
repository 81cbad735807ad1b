"""``python -m benchmarks.tune``: the study of :mod:`benchmarks.tune.study`."""

import runpy

runpy.run_module("benchmarks.tune.study", run_name="__main__", alter_sys=True)
