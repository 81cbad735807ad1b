"""Where a scenario's start command comes from: ``python -m benchmarks.tune.start_demand plant=P
[scenario=S] [--laws a,b] [overrides]`` (issue 26; docs/space-scenario.md).

A law's command at t = 0 (the controller's ``evaluate`` at the start state: its model, model
error and gains) is split by source, each as max_i |tau_i(0)| / a_i over the DoFs (a_i the
authority, :mod:`vmsctl.authority`; :func:`benchmarks.tune.plant_gains.start_utilization`):

- ``as is``: the scenario as composed;
- ``initial error``: the same with ``scenario.ee_amplitude`` = 0 (the reference at rest, the
  start ``offset`` the only error: K_d K_p x~(0) and the Lambda-weighted K_p terms);
- ``reference motion``: ``scenario.offset`` = 0 (no start error: what the end effector's
  reference asks at t = 0, K_d x_d_dot(0) + Lambda x_d_ddot(0));
- ``K_s term``: for SMC / CSMA, the sliding term Jbar^T K_s sgn(s) over every sign of s
  (:func:`benchmarks.tune.plant_gains.sliding_utilization`): its size whenever s != 0, whatever
  the error;

and one physical bound: the shortest rest-to-rest time in which the whole system (mass M,
``mujoco.mj_getTotalmass``) can be moved by the offset d along one axis with half of that axis'
authority, T = 2 sqrt(d M / (0.5 a)) (bang-bang; every smooth profile is slower).
Bad input is one line ``vmsctl: error: ...``, exit 2.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys

import numpy as np

__all__ = ["SOURCES", "demand_rows", "rest_to_rest_time", "main"]

SOURCES = ("as is", "initial error", "reference motion")


def _max_at(u: np.ndarray, labels: list[str]) -> str:
    i = int(np.argmax(u))
    return f"{u[i]:.3g} ({labels[i]})"


def rest_to_rest_time(offset: float, mass: float, authority: float,
                      fraction: float = 0.5) -> float:
    """T = 2 sqrt(d M / (fraction a)): the shortest time to move mass M by d from rest to rest
    with a force of at most fraction x a (accelerate half-way, brake half-way)."""
    return 2.0 * math.sqrt(abs(offset) * mass / (fraction * authority))


def demand_rows(container: dict, law: str) -> dict[str, str]:
    """Per source of :data:`SOURCES` (and ``K_s term`` for SMC / CSMA): the largest
    |tau_i(0)| / a_i and its DoF, for the composed ``container`` of ``law``."""
    from benchmarks.doctor import dof_labels
    from benchmarks.run import build_experiment
    from benchmarks.tune.plant_gains import SLIDING, sliding_utilization, start_utilization

    gains = {k: container["controller"][k] for k in ("kp", "kd", "ks")}
    labels = dof_labels(build_experiment(copy.deepcopy(container)).plant)
    out = {}
    for label, sc in zip(SOURCES, ({}, {"ee_amplitude": [0.0, 0.0, 0.0]},
                                   {"offset": [0.0, 0.0, 0.0]}), strict=True):
        c = copy.deepcopy(container)
        c["scenario"].update(sc)
        out[label] = _max_at(start_utilization(c, gains), labels)
    if law in SLIDING:
        out["K_s term"] = _max_at(sliding_utilization(container, gains), labels)
    return out


def main(argv: list[str] | None = None) -> int:
    import mujoco

    from benchmarks.run import build_experiment, error_message
    from benchmarks.tune.study import compose_experiment
    from vmsctl.errors import VmsctlError
    from vmsctl.plants.authority import dof_authority

    ap = argparse.ArgumentParser(prog="python -m benchmarks.tune.start_demand",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("overrides", nargs="*", help="plant=NAME [scenario=S] [key=value ...]")
    ap.add_argument("--laws", default="standard,hydrodynamic,smc,csma")
    a = ap.parse_args(argv)
    try:
        rows = {}
        for law in a.laws.split(","):
            c = compose_experiment([*a.overrides, f"controller={law}"])
            rows[law] = demand_rows(c, law)
        exp = build_experiment(copy.deepcopy(c))
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr)
        return 2
    cols = [*SOURCES, "K_s term"]
    print("max_i |tau_i(0)| / a_i by source (DoF)\n")
    print("| law | " + " | ".join(cols) + " |\n|---|" + "---|" * len(cols))
    for law, r in rows.items():
        print(f"| {law} | " + " | ".join(r.get(k, "-") for k in cols) + " |")
    mass = float(mujoco.mj_getTotalmass(exp.model))
    auth = dof_authority(exp.plant, exp.data)[:3]
    off = np.abs(np.asarray(c["scenario"]["offset"], dtype=float))
    t = [rest_to_rest_time(d, mass, ai) if ai > 0 else math.inf for d, ai in zip(off, auth,
                                                                                 strict=True)]
    print(f"\nsystem mass {mass:.1f} kg; offset {off.tolist()} m; base authority "
          f"{[round(float(v), 1) for v in auth]} N; shortest rest-to-rest time at half the "
          f"authority {max(t):.2f} s (transient {c['scenario']['transient']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
