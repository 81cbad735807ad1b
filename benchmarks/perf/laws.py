"""One performance row per control law (``python -m benchmarks.perf --laws ...``; also
``python -m benchmarks.perf_laws [--laws a,b] [--duration S] [--out FILE]``).

For each law, the paper's scenario (its shipped gains, 40 % model error, f = 1) in callback
mode (the controller at every RK4 stage) for ``duration`` simulated seconds after one warm-up
run: ``rtf_callback`` (simulated s per wall s, best of ``repeats``), ``eval_us`` (wall time per
controller evaluation in that run, stepping included), ``rtf_cpu`` / ``eval_cpu_us`` (the same
with the process' CPU time, ``time.process_time``, of that run: less inflated than wall time
when other processes share the cores), ``callback`` (``compiled`` or ``python``),
``meets_3x`` (rtf_callback >= 3, the baselines' target). The machine is shared: compare rows
of one report.
"""

from __future__ import annotations

import argparse
import sys
import time

__all__ = ["law_rows", "main", "ALL_LAWS"]

ALL_LAWS = ("standard", "hydrodynamic", "smc", "csma", "sta", "gsta", "osc", "osc_successive",
            "tpik")


def _conf(law: str, duration: float) -> dict:
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    import benchmarks  # noqa: F401  (schemas)
    from vmsctl.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", overrides=[f"controller={law}", "quiet=true",
                                           f"scenario.duration={duration}",
                                           f"scenario.transient={duration / 2}"])
    return OmegaConf.to_container(cfg, resolve=True)


def law_rows(laws=ALL_LAWS, duration: float = 1.0, repeats: int = 2) -> list[dict]:
    from vmsctl.sim.experiment import Experiment

    rows = []
    for law in laws:
        Experiment(_conf(law, min(duration, 0.05))).run()  # warm-up (compile / cache load)
        best, cpu = None, None
        for _ in range(repeats):
            exp = Experiment(_conf(law, duration))
            c0 = time.process_time()
            m = exp.run().metrics
            c = time.process_time() - c0
            if best is None or m["rtf"] > best["rtf"]:
                best = m
            cpu = c if cpu is None else min(cpu, c)
        ev = max(int(best["controller_evaluations"]), 1)
        rows.append({"law": law, "status": best["status"], "callback": best["callback"],
                     "rtf_callback": float(best["rtf"]),
                     "eval_us": float(best["wall_time"]) / ev * 1e6,
                     "rtf_cpu": float(best["sim_time"]) / cpu if cpu > 0 else float("nan"),
                     "eval_cpu_us": cpu / ev * 1e6,
                     "meets_3x": bool(best["rtf"] >= 3.0)})
    return rows


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.perf_laws", description=__doc__
                                 .split("\n\n")[0])
    ap.add_argument("--laws", default=",".join(ALL_LAWS))
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    rep = {"laws": law_rows([s for s in a.laws.split(",") if s], a.duration)}
    from benchmarks.perf.emit import emit_report

    emit_report(rep, a.out)
    return rep


if __name__ == "__main__":
    main(sys.argv[1:])
