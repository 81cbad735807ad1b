"""Where a job's start-up goes: ``python benchmarks/perf/startup_phases.py [overrides]``.

Runs ``python -m benchmarks.run [overrides]`` in this process (as its ``__main__`` does) with
a clock around each phase and prints one line ``STARTUP_PHASES {json}``, ms per phase (wall
and CPU), for ``benchmarks.perf.measure``'s ``cli_startup_phases`` (which adds ``interpreter``: the
process's wall time before and after this script's clock, i.e. Python's own start and exit).
Run it as a script (not with ``-m``) so that the ``benchmarks`` package is imported under the
clock:

- ``import_numpy``, ``import_mujoco`` (without GLFW, as ``benchmarks.run``), ``import_hydra``
  (Hydra + OmegaConf), ``import_harness`` (the ``benchmarks`` package: the config schemas in
  Hydra's ConfigStore and Hydra's plugin scan; ``benchmarks.run``);
- ``compose``: Hydra's composition up to the job function (incl. its output dir, logging, the
  callbacks' instantiation);
- ``import_vmsctl``: the modules a job imports on top (``vmsctl.sim.experiment``: numba, the
  kernels' modules);
- ``experiment``: :class:`vmsctl.sim.experiment.Experiment` (validation, MJCF compile, task stack,
  controller);
- ``numba_cache``: :func:`vmsctl._numba_cache.cached_cfunc` (numba's own cache load of the
  stage cfunc and, for CSMA, the decomposition kernel; scipy's Cython BLAS/LAPACK modules);
- ``compiled_callback``: the rest of :meth:`vmsctl.sim.compiled_callback.CompiledCallback.build`
(the
  forwarder, the probes, the context);
- ``run``: the closed loop minus the above;
- ``outputs``: the time series, metrics.json and provenance;
- ``other``: the rest of the job function and Hydra after it.

The phases are measured by wrapping the functions named above (the wrappers cost
microseconds); ``total`` is this process's time from the first import to the end.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

_T0 = time.perf_counter()
_C0 = time.process_time()
_ROOT = str(Path(__file__).resolve().parents[2])
if sys.path and Path(sys.path[0] or ".").resolve() == Path(__file__).resolve().parent:
    sys.path[0] = _ROOT  # run as a script: the project root, as ``python -m`` from it has
_PH: dict[str, list[float]] = {}


def _add(name: str, wall: float, cpu: float) -> None:
    w = _PH.setdefault(name, [0.0, 0.0])
    w[0] += wall
    w[1] += cpu


class _Clock:
    def __init__(self, name: str):
        self.name = name

    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()

    def __exit__(self, *exc):
        _add(self.name, time.perf_counter() - self.w, time.process_time() - self.c)


def _wrap(obj, attr: str, name: str, exclusive_of: tuple[str, ...] = ()):
    fn = getattr(obj, attr)

    def wrapper(*a, **k):
        before = {n: tuple(_PH.get(n, (0.0, 0.0))) for n in exclusive_of}
        w, c = time.perf_counter(), time.process_time()
        try:
            return fn(*a, **k)
        finally:
            dw, dc = time.perf_counter() - w, time.process_time() - c
            for n in exclusive_of:  # the nested phases are counted under their own names
                b, now = before[n], _PH.get(n, (0.0, 0.0))
                dw -= now[0] - b[0]
                dc -= now[1] - b[1]
            _add(name, dw, dc)

    setattr(obj, attr, wrapper)


def main() -> None:
    with _Clock("import_numpy"):
        import numpy  # noqa: F401
    with _Clock("import_mujoco"):
        if "MUJOCO_GL" not in os.environ:  # as benchmarks.run's __main__
            os.environ["MUJOCO_GL"] = "disable"
            import mujoco  # noqa: F401

            del os.environ["MUJOCO_GL"]
        import mujoco  # noqa: F401, F811
    with _Clock("import_hydra"):
        import hydra  # noqa: F401
        import omegaconf  # noqa: F401
    with _Clock("import_harness"):
        import benchmarks.run as run
    with _Clock("import_vmsctl"):
        import vmsctl.sim.compiled_callback as cbm
        import vmsctl.sim.experiment as sim
    _wrap(cbm, "cached_cfunc", "numba_cache")
    _wrap(sim.Experiment, "__init__", "experiment")
    _wrap(cbm.CompiledCallback, "build", "compiled_callback", exclusive_of=("numba_cache",))
    _wrap(sim.Experiment, "run", "run", exclusive_of=("compiled_callback", "numba_cache"))
    _wrap(run, "_write_timeseries", "outputs")
    _wrap(run, "write_json_atomic", "outputs")
    _wrap(run.provenance, "collect", "outputs")
    _wrap(run, "run_job", "job", exclusive_of=("experiment", "compiled_callback", "numba_cache",
                                               "run", "outputs"))
    sys.argv = ["benchmarks.run", *sys.argv[1:]]
    w, c = time.perf_counter(), time.process_time()
    try:
        run.cli()
    except SystemExit:
        pass
    dw, dc = time.perf_counter() - w, time.process_time() - c
    inner = [k for k in ("experiment", "compiled_callback", "numba_cache", "run", "outputs", "job")
             if k in _PH]
    jw = sum(_PH[k][0] for k in inner)
    jc = sum(_PH[k][1] for k in inner)
    job = _PH.pop("job", [0.0, 0.0])
    _add("other", job[0], job[1])
    _add("compose", dw - jw, dc - jc)
    out = {k: {"wall_ms": round(v[0] * 1e3, 1), "cpu_ms": round(v[1] * 1e3, 1)}
           for k, v in _PH.items()}
    out["total"] = {"wall_ms": round((time.perf_counter() - _T0) * 1e3, 1),
                    "cpu_ms": round((time.process_time() - _C0) * 1e3, 1)}
    print("STARTUP_PHASES " + json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
