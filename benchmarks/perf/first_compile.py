"""What a fresh checkout's first run pays to compile the kernels (``numba_first_compile`` of
``python -m benchmarks.perf``; also ``python -m benchmarks.perf.first_compile [--laws a,b]``).

Each measurement is a subprocess with an empty numba cache (a temporary ``NUMBA_CACHE_DIR``)
that runs short jobs (0.02 s of the short scenario, everything a job compiles: the compiled
callback's stage of the law's variant, the decomposition kernel of a boundary-layer law's
bandwidth, a law in Python's evaluation) and reports, per job, the wall and CPU seconds
(``time.process_time``: less inflated than wall time when other processes share the cores)
and the seconds numba held its compiler lock (numba's event ``numba:compiler_lock``,
as :func:`vmsctl.kernels.compiling.seconds` counts them):

- ``per_law``: one cold process per law (the first run of that law alone);
- ``table2``: one cold process running Table 2's four laws one after the other, as the basic
  launcher runs a sweep (the first job compiles, the others load what it compiled).

The law ``tanh_smc`` is the README's user law (examples/my_controller.py, CSMA's gains). The
machine's load (``os.getloadavg``) is recorded before and after: on a shared machine, compare
numbers of one report.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["TABLE", "TABLE2", "first_compile", "report", "table_of", "write_table", "main"]

ROOT = Path(__file__).resolve().parents[2]
TABLE2 = ("standard", "hydrodynamic", "smc", "csma")

_CODE = """
import json, sys, time
sys.path.insert(0, {root!r})
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
import benchmarks  # noqa: F401 (schemas)
from vmsctl.sim.experiment import Experiment, PROJECT_ROOT
from numba.core import event
lock = event.TimingListener()  # seconds with numba's compiler lock held (nested: once)
event.register("numba:compiler_lock", lock)
lock_s = lambda: lock.duration if lock.done else 0.0  # noqa: E731

rows = {{}}
for law in {laws!r}:
    over = ["quiet=true", "scenario=short", "scenario.duration=0.02", "scenario.transient=0.01"]
    if law == "tanh_smc":
        from examples.my_controller import register
        register()
        over += ["controller=csma", "controller.name=tanh_smc"]
    else:
        over += [f"controller={{law}}"]
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base=None):
        cfg = OmegaConf.to_container(compose("config", overrides=over), resolve=True)
    t0, c0, k0 = time.perf_counter(), time.process_time(), lock_s()
    r = Experiment(cfg).run()
    rows[law] = dict(wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0,
                     compile_s=lock_s() - k0, callback=r.metrics["callback"],
                     status=r.status)
print(json.dumps(rows))
"""


def first_compile(laws) -> dict:
    """The jobs of ``laws`` run one after the other in one subprocess with an empty numba
    cache: per law, {wall_s, cpu_s, compile_s, callback, status}."""
    with tempfile.TemporaryDirectory(prefix="vmsctl-numba-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        code = _CODE.format(root=str(ROOT), laws=tuple(laws))
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env=env, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def report(laws=("tanh_smc",), table2: bool = True) -> dict:
    """``per_law`` (one cold process each), ``table2`` (the sweep's four laws in one cold
    process, ``total_*``: their sums) and the load average before and after."""
    rep: dict = {"load_before": list(os.getloadavg()), "cpus": os.cpu_count()}
    rep["per_law"] = {law: first_compile([law])[law] for law in laws}
    if table2:
        rows = first_compile(TABLE2)
        rep["table2"] = {"jobs": rows, **{f"total_{k}": sum(r[k] for r in rows.values())
                                          for k in ("wall_s", "cpu_s", "compile_s")}}
    rep["load_after"] = list(os.getloadavg())
    return rep


#: where :func:`write_table` puts the seconds vmsctl.kernels.compiling announces
TABLE = ROOT / "vmsctl" / "kernels" / "first_compile.json"


def table_of(rep: dict) -> dict:
    """The announced seconds per entry point from a report, as CPU seconds (what a quiet
    machine's wall time comes to; the lock's wall time grows with the load): the Table 2
    sweep's first job compiles the hierarchy variant's stage, its CSMA job the decomposition
    kernel (the bandwidth), the user law the Python-law evaluation and that kernel; each less
    a job that compiles nothing (the sweep's second, hydrodynamic)."""
    jobs = rep["table2"]["jobs"]
    warm = jobs["hydrodynamic"]["cpu_s"]
    out = {"stage:hierarchy": jobs["standard"]["cpu_s"] - warm,
           "decompose_kernel": jobs["csma"]["cpu_s"] - warm}
    if "tanh_smc" in rep.get("per_law", {}):
        out["evaluate:python_law"] = (rep["per_law"]["tanh_smc"]["cpu_s"] - warm
                                      - out["decompose_kernel"])
    return {k: round(max(float(v), 0.0), 1) for k, v in out.items()}


def write_table(rep: dict, path: Path = TABLE) -> dict:
    """Write :func:`table_of` with the load it was measured under (the file
    vmsctl.kernels.compiling reads)."""
    table = {"seconds": table_of(rep), "load_before": rep["load_before"],
             "load_after": rep["load_after"], "cpus": rep["cpus"],
             "command": "python -m benchmarks.perf.first_compile --write-table"}
    path.write_text(json.dumps(table, indent=1) + "\n")
    return table


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--laws", default="tanh_smc",
                    help="comma-separated laws, one cold process each ('' for none)")
    ap.add_argument("--table2", action=argparse.BooleanOptionalAction, default=True,
                    help="also the Table 2 sweep's four laws in one cold process")
    ap.add_argument("--out", help="write the JSON report here as well")
    ap.add_argument("--write-table", action="store_true",
                    help=f"write the announced seconds to {TABLE.relative_to(ROOT)}")
    a = ap.parse_args(argv)
    rep = report([x for x in a.laws.split(",") if x], a.table2)
    if a.write_table:
        rep["table"] = write_table(rep)
    text = json.dumps(rep, indent=2)
    print(text)
    if a.out:
        Path(a.out).write_text(text + "\n")
    return rep


if __name__ == "__main__":
    main()
