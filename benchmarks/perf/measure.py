"""Performance report: ``python -m benchmarks.perf [--out FILE] [--sweep-duration S]``.

Measures, in one run on this machine (one process, one core unless stated):

- ``plant_step_us``: a bare RK4 plant step with zero control (no callback);
- ``controller_eval_us``: one full CSMA evaluation (model terms, hierarchy, derivatives along
  the flow, law, allocation) at the paper's initial state, default backend (numba: the fused
  kernel :func:`vmsctl.kernels.fused_evaluate`);
- ``controller_eval_us_numpy``: the same with the numpy reference backend;
- ``compiled_stage_us``: one RK4 stage of the compiled control callback (disturbance, M,
  fused evaluation, ctrl; no Python), from closed-loop steps minus bare steps;
- ``rtf_callback``: closed loop, controller at every RK4 stage, simulated s per wall s, with
  the default compiled callback (``rtf_callback_python``: ``sim.compiled=false``);
- ``rtf_sampled``: closed loop, 1 kHz zero-order hold (``rtf_sampled_python`` likewise);
- ``rtf_callback_montecarlo``: ``rtf_callback`` with the Monte Carlo study's controller
  (``model_error.kind=random`` and ``sensing=noisy``'s noise, seed 0: the controller's own
  model and MjData, :mod:`vmsctl.sim.sensed_callback`); ``montecarlo_over_exact`` = it /
  ``rtf_callback`` (issue 28: at least 0.85); ``rtf_callback_montecarlo_python``: the same
  with ``sim.compiled=false`` (``--montecarlo-only``: just these four);
  each RTF is the best of ``rtf_repeats`` runs;
- ``sweep_wall_s_basic`` / ``sweep_wall_s_joblib``: the Table 2 sweep (4 laws) through the real
  Hydra launchers, basic and joblib (2 workers), with ``scenario.duration`` = --sweep-duration
  (0 skips them); ``sweep_duration_s`` records which duration was measured;
  ``sweep_end_s_basic``: the basic sweep's end, from its last job's ``metrics.json`` to the
  process's exit (the tables, the figures, the exit);
- ``cli_job_wall_s``: ``python -m benchmarks.run controller=csma`` (the 20 s paper job) timed
  as a user runs it, process start to exit, best of 3; ``cli_job_rtf`` = 20 s / that;
  ``cli_startup_s``: the same command for a 0.1 s job (start-up, composition, model, compiled
  path, outputs), best of 3; ``cli_startup_phases``: ms per phase of that start-up (wall and
  CPU; :mod:`benchmarks.perf.startup_phases`), one run;
- ``rtf_user_law``: the closed loop (callback mode) with a law the kernels do not have (the
  README's tanh law, :class:`examples.my_controller.TanhSlidingLaw`): its Python ``torque``
  on the compiled hierarchy;
- ``controller_eval_us_snake``: controller_eval_us for generated snakes with 8, 16, 32 joints;
- ``numba_first_compile_s``: the compile time a fresh checkout's first Table 2 sweep pays
  (seconds with numba's compiler lock held, its four jobs in one process with an empty numba
  cache); ``numba_first_compile``: that sweep per job and one cold process per law (wall, CPU
  and compile seconds, the load average; :mod:`benchmarks.perf.first_compile`);
  ``numba_cache_load_s``: the first calls from this checkout's cache (what every new process
  pays).

- ``laws`` (``--laws a,b|all``; ``--laws-only`` for just these): one row per law,
  :mod:`benchmarks.perf.laws` (rtf_callback, eval_us, callback kind, meets_3x).

Timings are medians of repeats; the machine is shared, so compare ratios from one report.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from benchmarks.perf.emit import emit_report
from vmsctl.config import ExperimentConf
from vmsctl.plants.generators.aiauv import SnakeParams, snake_xml
from vmsctl.sim.experiment import Experiment

ROOT = Path(__file__).resolve().parents[2]


def _median_us(fn, number: int, repeat: int = 5) -> float:
    vals = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        vals.append((time.perf_counter() - t0) / number * 1e6)
    return float(statistics.median(vals))


def plant_step_us() -> float:
    e = Experiment(perf_conf())
    m, d = e.model, e.data
    mujoco.set_mjcb_control(None)
    return _median_us(lambda: mujoco.mj_step(m, d), 2000)


def perf_conf(**over) -> ExperimentConf:
    c = ExperimentConf()
    c.quiet = True
    c.sim.progress_every = 0.0
    for k, v in over.items():
        sec, key = k.split(".")
        setattr(getattr(c, sec), key, v)
    return c


def controller_eval_us(mjcf: str | None = None, backend: str = "numba") -> float:
    over = {"controller.backend": backend}
    if mjcf:
        over["plant.mjcf"] = mjcf
    e = Experiment(perf_conf(**over))
    e.controller.evaluate(e.data)  # warm-up (and JIT load)
    return _median_us(lambda: e.controller.evaluate(e.data), 100)


RTF_REPEATS = 3


#: the Monte Carlo study's controller (conf/model_error/random.yaml, conf/sensing/noisy.yaml)
MONTECARLO = {"model_error.kind": "random", "model_error.inertia_scale": 1.0,
              "model_error.coriolis_scale": 1.0, "sensing.q_std": 0.001,
              "sensing.zeta_std": 0.001}


def rtf(control: str, duration: float, compiled: bool = True, **extra) -> float:
    """Simulated s per wall s of the closed loop (recorder included), after a warm-up run that
    loads the compiled kernels and builds the process's C callback: the best of
    :data:`RTF_REPEATS` runs (the least disturbed by other work on a shared machine);
    ``extra``: more config keys (e.g. :data:`MONTECARLO`)."""
    over = {"sim.control": control, "scenario.duration": duration, "scenario.transient": 0.0,
            "sim.compiled": compiled, **extra}
    Experiment(perf_conf(**{**over, "scenario.duration": 0.01})).run()
    best = 0.0
    for _ in range(RTF_REPEATS):
        r = Experiment(perf_conf(**over)).run()
        assert r.metrics["callback"] == ("compiled" if compiled else "python")
        best = max(best, float(r.metrics["rtf"]))
    return best


def compiled_stage_us() -> float:
    """One RK4 stage of the compiled callback (disturbance, M, fused evaluation, ctrl): the
    time of a closed-loop mj_step minus a bare plant step, over 4, measured back to back."""
    from vmsctl.sim.compiled_callback import CompiledCallback

    e = Experiment(perf_conf())
    m, d = e.model, e.data
    cb = CompiledCallback.build(e.controller, e.disturbance, d, sampled=False)

    def step():
        cb.begin_step(True)
        mujoco.mj_step(m, d)

    with cb.installed():
        step()
        loop = _median_us(step, 500)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    mujoco.mj_forward(m, d)
    bare = _median_us(lambda: mujoco.mj_step(m, d), 500)
    return (loop - bare) / 4.0


def sweep_wall(launcher: str, duration: float) -> float:
    return sweep_times(launcher, duration)["wall_s"]


def sweep_times(launcher: str, duration: float) -> dict[str, float]:
    """The Table 2 sweep through ``launcher``: ``wall_s`` (process start to exit) and
    ``end_s``, the sweep's end: from its last job's end (the newest ``metrics.json``, written
    last by each job) to the process's exit: the aggregation (tables, figures) and exit."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "benchmarks.run", "-m", "experiment=table2",
               f"scenario.duration={duration}", f"scenario.transient={min(5.0, duration / 2)}",
               "quiet=true", f"hydra.sweep.dir={tmp}"]
        if launcher != "basic":
            cmd.append(f"hydra/launcher={launcher}")
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        exit_time = time.time()
        last = max(f.stat().st_mtime for f in Path(tmp).glob("*/metrics.json"))
        return {"wall_s": wall, "end_s": exit_time - last}


CLI_REPEATS = 3


def cli_wall(duration: float, repeats: int = CLI_REPEATS, *extra: str) -> float:
    """Wall seconds of ``python -m benchmarks.run controller=csma scenario.duration=...``
    (process start to exit, outputs written), the best of ``repeats``."""
    best = math.inf
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            # the transient is at most half the run (a 0.1 s job must not be refused for an
            # empty steady state; the 20 s job keeps the paper's 5 s)
            cmd = [sys.executable, "-m", "benchmarks.run", "controller=csma",
                   f"scenario.duration={duration}", f"scenario.transient={min(5.0, duration / 2)}",
                   "quiet=true", f"hydra.run.dir={tmp}/{i}", *extra]
            t0 = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            best = min(best, time.perf_counter() - t0)
    return best


def cli_startup_phases() -> dict:
    """ms per phase (wall and CPU) of one 0.1 s job's start-up, from
    ``benchmarks/perf/startup_phases.py`` (the same command as ``cli_startup_s``, with a clock
    around each phase); ``interpreter``: the process's wall time outside that script's clock
    (Python's start, site, exit)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(ROOT / "benchmarks" / "perf" / "startup_phases.py"),
               "controller=csma",
               "scenario.duration=0.1", "scenario.transient=0.05", "quiet=true",
               f"hydra.run.dir={tmp}/phases"]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
        wall_ms = (time.perf_counter() - t0) * 1e3
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("STARTUP_PHASES ")][-1]
    phases = json.loads(line.split(" ", 1)[1])
    phases["interpreter"] = {"wall_ms": round(wall_ms - phases["total"]["wall_ms"], 1)}
    phases["process"] = {"wall_ms": round(wall_ms, 1)}
    return phases


def rtf_user_law(duration: float) -> float:
    """rtf of the closed loop (callback mode) with the example's tanh law (Python law on the
    compiled hierarchy; the Python callback), best of :data:`RTF_REPEATS`."""
    sys.path.insert(0, str(ROOT))
    from examples.my_controller import TanhSlidingLaw, register

    register()
    over = {"sim.control": "callback", "scenario.duration": duration,
            "scenario.transient": 0.0, "controller.name": TanhSlidingLaw.name}
    Experiment(perf_conf(**{**over, "scenario.duration": 0.01})).run()
    best = 0.0
    for _ in range(RTF_REPEATS):
        r = Experiment(perf_conf(**over)).run()
        assert r.metrics["callback"] == "python"
        best = max(best, float(r.metrics["rtf"]))
    return best


def snake_eval_us(n_joints: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"snake{n_joints}.xml")
        with open(path, "w") as fh:
            fh.write(snake_xml(SnakeParams(n_joints=n_joints), model_name=f"snake{n_joints}"))
        return controller_eval_us(path)


_LOAD_CODE = """
import json, time, numpy as np
from benchmarks.perf.measure import perf_conf
from vmsctl.sim.compiled_callback import CompiledCallback
from vmsctl.sim.experiment import Experiment
from vmsctl.kernels import decompose_kernel
e = Experiment(perf_conf())
t0 = time.perf_counter()
e.controller.evaluate(e.data)  # the fused evaluation's variant (and its helpers)
t1 = time.perf_counter()
decompose_kernel(np.eye(2, 3), np.array([1, 1]), np.eye(3), 0.01, np.zeros(2, dtype=np.int64),
                 False)  # the compiled decomposition (law_inputs, ControlOutput.decomposition)
t2 = time.perf_counter()
cb = CompiledCallback.build(e.controller, e.disturbance, e.data, sampled=False)
with cb.installed():  # the compiled callback's stage of this variant and the C callback
    pass
t3 = time.perf_counter()
print(json.dumps({"fused_evaluate": t1 - t0, "decompose_kernel": t2 - t1,
                  "compiled_callback": t3 - t2}))
"""


def numba_cache_load() -> dict:
    """Seconds the first call of each compiled kernel costs from this checkout's cache (the
    load every new process pays; a kernel missing from the cache is compiled into it)."""
    out = subprocess.run([sys.executable, "-c", _LOAD_CODE], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def numba_first_compile(laws=("tanh_smc",)) -> dict:
    """The first compile of a fresh checkout, cold cache (:mod:`benchmarks.perf.first_compile`):
    per law and for the Table 2 sweep."""
    from benchmarks.perf.first_compile import report

    return report(laws)


def numba_first_compile_s() -> float:
    """The Table 2 sweep's first compile: seconds with numba's compiler lock held."""
    return float(numba_first_compile(laws=())["table2"]["total_compile_s"])


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="write the JSON report here as well")
    ap.add_argument("--rtf-duration", type=float, default=2.0, help="simulated s per RTF run")
    ap.add_argument("--cli", action=argparse.BooleanOptionalAction, default=True,
                    help="time the command-line jobs (cli_job_wall_s, cli_startup_s)")
    ap.add_argument("--sweep-duration", type=float, default=0.0,
                    help="scenario.duration of the timed Table 2 sweeps (0: skip; 20: full)")
    ap.add_argument("--laws", default="",
                    help="comma-separated laws: one row each under 'laws' (benchmarks.perf_laws;"
                         " 'all': every law of Table 1 and the baselines); --laws-only: only")
    ap.add_argument("--laws-only", action="store_true", help="skip everything but --laws")
    ap.add_argument("--ratios", action="store_true",
                    help="only issue 25's ratios and montecarlo_runs_per_min "
                         "(benchmarks.perf.ratios): --job-duration, --sweep-duration, "
                         "--launchers, --montecarlo-seeds")
    ap.add_argument("--job-duration", type=float, default=20.0,
                    help="--ratios: scenario.duration of the timed job and its bare loop")
    ap.add_argument("--launchers", default="basic,joblib",
                    help="--ratios: comma-separated launchers of the timed Table 2 sweeps")
    ap.add_argument("--montecarlo-seeds", type=int, default=0,
                    help="--ratios: seeds per law of the timed Monte Carlo (0: skip)")
    ap.add_argument("--montecarlo-launcher", default="joblib",
                    help="--ratios: the Monte Carlo's launcher (2 workers)")
    ap.add_argument("--montecarlo-only", action="store_true",
                    help="only rtf_callback and the Monte Carlo controller's (montecarlo_*)")
    a = ap.parse_args(argv)
    if a.laws_only:
        return _laws_report(a)
    if a.ratios:
        return _ratios_report(a)
    if a.montecarlo_only:
        rep = montecarlo_rtf(a.rtf_duration)
        emit_report(rep, a.out)
        return rep
    rep: dict = {"machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
                             "mujoco": mujoco.__version__, "numpy": np.__version__}}
    rep["plant_step_us"] = plant_step_us()
    rep["controller_eval_us"] = controller_eval_us()
    rep["controller_eval_us_numpy"] = controller_eval_us(backend="numpy")
    rep["eval_over_step"] = rep["controller_eval_us"] / rep["plant_step_us"]
    rep["compiled_stage_us"] = compiled_stage_us()
    rep["rtf_callback"] = rtf("callback", a.rtf_duration)
    rep["rtf_sampled"] = rtf("sampled", a.rtf_duration)
    rep.update(montecarlo_rtf(a.rtf_duration, exact=rep["rtf_callback"]))
    rep["rtf_callback_python"] = rtf("callback", a.rtf_duration, compiled=False)
    rep["rtf_sampled_python"] = rtf("sampled", a.rtf_duration, compiled=False)
    rep["rtf_user_law"] = rtf_user_law(a.rtf_duration)
    rep["rtf_duration_s"] = a.rtf_duration
    rep["rtf_repeats"] = RTF_REPEATS
    rep["controller_eval_us_snake"] = {str(n): snake_eval_us(n) for n in (8, 16, 32)}
    rep["numba_first_compile"] = numba_first_compile()
    rep["numba_first_compile_s"] = rep["numba_first_compile"]["table2"]["total_compile_s"]
    numba_cache_load()  # fills this checkout's cache if an edit emptied it
    rep["numba_cache_load_s"] = float(sum(numba_cache_load().values()))
    if a.laws:
        rep["laws"] = _laws_report(a, write=False)["laws"]
    if a.cli:
        rep["cli_job_wall_s"] = cli_wall(20.0)
        rep["cli_job_rtf"] = 20.0 / rep["cli_job_wall_s"]
        rep["cli_startup_s"] = cli_wall(0.1)
        rep["cli_startup_phases"] = cli_startup_phases()
    if a.sweep_duration > 0:
        rep["sweep_duration_s"] = a.sweep_duration
        basic = sweep_times("basic", a.sweep_duration)
        rep["sweep_wall_s_basic"] = basic["wall_s"]
        rep["sweep_end_s_basic"] = basic["end_s"]
        rep["sweep_wall_s_joblib"] = sweep_wall("joblib", a.sweep_duration)
    emit_report(rep, a.out)
    return rep


def _ratios_report(a) -> dict:
    """``--ratios``: :func:`benchmarks.perf.ratios.measure` with the machine's load."""
    from benchmarks.perf.ratios import measure

    rep = {"machine": {"cpus": os.cpu_count(), "load_before": os.getloadavg()}}
    rep["numba_cache_load"] = numba_first_compile(cache=True)
    rep["numba_cache_load_s"] = float(sum(rep["numba_cache_load"].values()))
    rep.update(measure(a.job_duration, a.sweep_duration,
                       tuple(x for x in a.launchers.split(",") if x), a.montecarlo_seeds,
                       a.montecarlo_launcher))
    rep["machine"]["load_after"] = os.getloadavg()
    emit_report(rep, a.out)
    return rep


def montecarlo_rtf(duration: float, exact: float | None = None) -> dict:
    """``rtf_callback`` (measured here unless ``exact`` gives it), ``rtf_callback_montecarlo``,
    their ratio ``montecarlo_over_exact`` and ``rtf_callback_montecarlo_python``."""
    rep = {"rtf_callback": rtf("callback", duration) if exact is None else exact,
           "rtf_callback_montecarlo": rtf("callback", duration, **MONTECARLO)}
    rep["montecarlo_over_exact"] = rep["rtf_callback_montecarlo"] / rep["rtf_callback"]
    rep["rtf_callback_montecarlo_python"] = rtf("callback", duration, compiled=False,
                                                **MONTECARLO)
    return rep


def _laws_report(a, write: bool = True) -> dict:
    """One row per law (:func:`benchmarks.perf.laws.law_rows`, ``--rtf-duration`` each)."""
    from benchmarks.perf.laws import ALL_LAWS, law_rows

    laws = ALL_LAWS if a.laws in ("", "all") else [x for x in a.laws.split(",") if x]
    rep = {"laws": law_rows(laws, a.rtf_duration)}
    if write:
        emit_report(rep, a.out)
    return rep


if __name__ == "__main__":
    main()
