"""Gains that meet each law's conditions on a plant: ``python -m benchmarks.plant_gains
plant=NAME [scenario=S] [--jobs N] [--no-write] [overrides]`` (issue 26, item 3; procedure and
measured tables: docs/disturbances-and-gains.md).

The procedure, for the Table 1 laws (standard (12), hydrodynamic (13), SMC (14), CSMA (16)) on
``plant=NAME`` in scenario ``S`` (default ``NAME_short``, the plant's CI scenario, with the
disturbance that scenario composes: on the UVMS and the space plant f_i = 0.1 x the
authority of DoF i, :mod:`vmsctl.plants.authority`):

1. **Start set.** The ``lambda_rate`` gains (:func:`benchmarks.doctor.lambda_rate_gains`): the
   paper's K'_p, and K'_d, K'_s per task direction scaled by Lambda_i[k, k] / 2.81 kg (the
   paper's closed-loop rates on the plant's inertia), at the start state.
2. **Sliding condition (SMC, CSMA).** The paper's proof of Theorem 10 needs
   K'_s_i,kk >= |(Jbar_i^+T f)_k| for every task i and direction k (the line after (26)).
   At the start state (:func:`benchmarks.doctor.sliding_margins`, the doctor's and the run
   recorder's definition) each direction's K'_s is raised to at least (1 + :data:`MARGIN`)
   |(Jbar_i^+T f)_k| (never lowered). One run at the scenario's f then gives the margin's
   minimum over the run (``sliding_margin_<task>``); where it is still negative, every
   direction of that task's floor is raised in proportion to the deficit (task i's floor x
   (D_i + deficit_i) / D_i, D_i its largest |Jbar_i^+T f| at the start; a task inactive at
   the start, D_i = 0, gets (1 + MARGIN) deficit_i added) and the run repeated, at most
   ``--iterations`` times (default 1) (:func:`raise_for_run_margins`).
2b. **Authority cap** (``--authority-cap RHO``; off by default, see below). The command the
   law gives at the start (tau(0) of the controller's own
   terms, its model and model error included, :func:`start_utilization`) may take at most
   :data:`AUTHORITY_FRACTION` of each DoF's authority a_i (:mod:`vmsctl.plants.authority`):
   max_i |tau_i(0)| / a_i <= rho. Where the step-1/2 set exceeds it, K'_p and K'_d (and K'_s
   above its sliding floor) are scaled by the largest sigma in (0, 1] that meets it
   (:func:`authority_cap`, bisection on sigma); K'_s never drops below its step-2 floor. A set
   that cannot meet the cap even at sigma = :data:`SIGMA_MIN` (the floor or gravity alone
   demand more) is infeasible, and so is one whose K'_s the run correction of step 2 raised
   past the cap: the sliding condition and the cap are separate requirements. With the cap
   the sets are written as ``NAME_capped`` and the record as ``NAME_capped.json``; without it
   the start utilisation max_i |tau_i(0)| / a_i is still recorded. Off by default because,
   measured on the space plant (docs/disturbances-and-gains.md), the capped sets
   (sigma ~ 0.002-0.003) lose control at f = 0: not valid plant sets by step 4.
3. **Budget.** The reference is (12) with its step-1 gains at the scenario's f. A set is
   *inside the budget* when, for thrusters and joints each, its energy proxy is at most the
   reference's and its saturated fraction at most max(the reference's,
   :data:`SATURATION_FLOOR`) (:func:`benchmarks.tune.study.score` with budgets 1.0: the fairness
   rule
   as written, issue 26 item 4).
4. **f = 0.** Every set is also run with ``disturbance=none``; a set that ends above its
   initial error there (steady-state mean ee position error > the error at t = 0) is not a
   valid plant set.

Each law's verdict is ``feasible`` or ``infeasible: <every reason>`` (sliding margin still
negative, energy or saturation over the budget, losing control at f = 0, a run that failed or
diverged). The set is written either way (``conf/controller/<law>.yaml``, set ``NAME``, the
plant's ``plant.gain_set``; ``--no-write``: not), its verdict in the comment above it, and
everything measured (gains, start and run margins, both runs' metrics, the reference's) to
``benchmarks/plant_gains/NAME.json``, the file the claims and results read. Bad input
(unknown plant or key) is one line ``vmsctl: error: ...``, exit 2.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import re
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks.doctor import recorded_verdict  # noqa: F401 - the tool's verdicts, read here too

__all__ = ["MARGIN", "SATURATION_FLOOR", "LAWS", "start_gains", "start_state", "with_set",
           "sliding_floor", "raise_for_run_margins", "AUTHORITY_FRACTION", "start_utilization",
           "scaled_gains", "authority_cap", "judge", "recorded_verdict",
           "write_gain_set", "main"]

ROOT = Path(__file__).resolve().parents[2]
OUT_DIR = ROOT / "benchmarks" / "plant_gains"
#: relative margin of the sliding condition: K'_s >= (1 + MARGIN) |Jbar_i^+T f|
MARGIN = 0.25
#: saturated-fraction floor of the budget (a reference that never saturates allows 1 %)
SATURATION_FLOOR = 0.01
#: the fraction rho of each DoF's authority the command at the start may take (step 2b)
AUTHORITY_FRACTION = 0.5
#: the smallest gain scaling the cap searches (below it the set is infeasible)
SIGMA_MIN = 1e-3
#: the laws the procedure sets gains for
LAWS = ("standard", "hydrodynamic", "smc", "csma")
SLIDING = ("smc", "csma")
_BUDGET = {"energy_budget": 1.0, "saturation_budget": 1.0,
           "saturation_floor": SATURATION_FLOOR, "penalty": 10.0, "pos_weight": 0.5}
#: what the JSON keeps of each run's metrics
_KEEP = ("status", "message", "pos_mean_cm", "pos_max_cm", "ori_mean", "ori_max",
         "initial_pos_cm", "energy_thrusters", "energy_joints", "saturated_fraction_thrusters",
         "saturated_fraction_joints", "cause", "wall_time")



def _compose(overrides: list[str]) -> dict:
    from benchmarks.tune.study import compose_experiment

    return compose_experiment(overrides)


def start_state(container: dict):
    """The built experiment, its law inputs and the doctor's sliding margins at the start."""
    from benchmarks.doctor import disturbance_qfrc, sliding_margins
    from benchmarks.run import build_experiment

    exp = build_experiment(copy.deepcopy(container))
    x, dec, _ = exp.controller.law_inputs(exp.data, 0.0)
    return exp, x, sliding_margins(exp, x, dec, disturbance_qfrc(exp))


def start_gains(container: dict, law: str) -> dict:
    """Step 1: the lambda_rate set of ``law`` on the composed experiment's start state."""
    from benchmarks.doctor import lambda_rate_gains

    exp, x, _ = start_state(container)
    return lambda_rate_gains(exp, x, law)


def _r4(v) -> float:
    return float(f"{float(v):.4g}")


def sliding_floor(margins: list[dict], ks: list, scale=None) -> list:
    """Step 2: per task, K'_s direction k raised to (1 + MARGIN) |(Jbar_i^+T f)_k| x
    ``scale[i]`` (default 1), from the doctor's margins at the start; never lowered."""
    out = []
    for i, (r, k) in enumerate(zip(margins, ks, strict=True)):
        floor = (1.0 + MARGIN) * np.asarray(r["Jf"], dtype=float) * (1.0 if scale is None
                                                                      else scale[i])
        kv = np.maximum(np.atleast_1d(np.asarray(k, dtype=float)), floor)
        out.append([_r4(a) for a in kv] if np.ndim(k) else _r4(kv[0]))
    return out


def raise_for_run_margins(margins: list[dict], ks: list, metrics: dict) -> tuple[list, bool]:
    """Step 2's correction from a run's minimum margins (``sliding_margin_<task>``): a task
    with margin v < 0 that the disturbance reaches at the start (D_i > 0) gets its floor
    scaled by (D_i - v) / D_i (:func:`sliding_floor`); one it does not reach there (inactive
    at the start, D_i = 0) gets (1 + MARGIN) |v| added to every direction. (new K'_s, whether
    anything was raised)."""
    scale, add = [], []
    for r in margins:
        v = metrics.get(f"sliding_margin_{r['task']}")
        neg = isinstance(v, float) and v < 0
        d = r["disturbance"]
        scale.append((d - v) / d if neg and d > 0 else 1.0)
        add.append((1.0 + MARGIN) * -v if neg and not d > 0 else 0.0)
    out = sliding_floor(margins, ks, scale)
    out = [[_r4(a + add[i]) for a in k] if isinstance(k, list) else _r4(k + add[i])
           for i, k in enumerate(out)]
    return out, any(s != 1.0 for s in scale) or any(add)


def start_utilization(container: dict, gains: dict) -> np.ndarray:
    """|tau_i(0)| / a_i per DoF: the law's command at the start state (the controller's
    ``evaluate`` at t = 0: its model, model error and gains) in the paper's coordinates
    (base-linear rows body-fixed, as :func:`vmsctl.plants.authority.paper_actuator_map`) against
    each
    DoF's authority a_i (:func:`vmsctl.plants.authority.dof_authority`); inf where a_i = 0 and
    tau_i != 0."""
    from benchmarks.run import build_experiment
    from vmsctl.plants.authority import dof_authority

    exp = build_experiment(copy.deepcopy(with_set(container, gains, False)))
    tau = np.array(exp.controller.evaluate(exp.data, 0.0).tau, dtype=float)
    tau[:3] = exp.plant.base_rotation(exp.data).T @ tau[:3]
    a = dof_authority(exp.plant, exp.data)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(a > 0, np.abs(tau) / np.where(a > 0, a, 1.0),
                        np.where(np.abs(tau) > 0, math.inf, 0.0))


def _scale(v, sigma: float, floor=None):
    """``v`` (a gain, or a per-task list of scalars / per-direction lists) x sigma, not below
    ``floor`` (same shape) where given."""
    if isinstance(v, list):
        return [_scale(a, sigma, None if floor is None else floor[i]) for i, a in enumerate(v)]
    out = float(v) * sigma
    return _r4(out if floor is None else max(out, float(floor)))


def scaled_gains(gains: dict, sigma: float, ks_floor=None) -> dict:
    """Step 2b's family: K'_p, K'_d, K'_s x sigma, K'_s not below ``ks_floor`` (the sliding
    floor of step 2; None: no floor)."""
    return dict(gains, kp=_scale(gains["kp"], sigma), kd=_scale(gains["kd"], sigma),
                ks=_scale(gains["ks"], sigma, ks_floor))


def authority_cap(container: dict, gains: dict, ks_floor=None, rho: float = AUTHORITY_FRACTION,
                  steps: int = 10) -> dict:
    """Step 2b: the largest sigma in [SIGMA_MIN, 1] with max_i |tau_i(0)| / a_i <= rho for
    :func:`scaled_gains` (bisection on log sigma, ``steps`` halvings; the utilisation grows
    with sigma: (12)-(16) at rest are K'_d K'_p x~ and Lambda-weighted K'_p terms plus the
    fixed g and K'_s sgn(s)). Returns sigma, the gains, the utilisation per DoF at sigma and at
    sigma = 1, and ``why`` (None, or the reason no sigma meets the cap)."""
    u1 = start_utilization(container, gains)
    rec = {"rho": rho, "utilization_uncapped": [_r4(v) for v in u1]}
    if np.max(u1) <= rho:
        return rec | {"sigma": 1.0, "gains": gains, "utilization": rec["utilization_uncapped"],
                      "why": None}
    lo_g = scaled_gains(gains, SIGMA_MIN, ks_floor)
    u0 = start_utilization(container, lo_g)
    if np.max(u0) > rho:
        i = int(np.argmax(u0))
        return rec | {"sigma": SIGMA_MIN, "gains": lo_g, "utilization": [_r4(v) for v in u0],
                      "why": f"authority cap: DoF {i} needs {u0[i]:.3g} of its authority at "
                             f"the start (> {rho}) even with K'_p, K'_d x {SIGMA_MIN}"
                             + (" (K'_s at its sliding floor)" if ks_floor is not None else "")}
    a, b, ub = math.log(SIGMA_MIN), 0.0, u0
    for _ in range(steps):
        mid = 0.5 * (a + b)
        um = start_utilization(container, scaled_gains(gains, math.exp(mid), ks_floor))
        if np.max(um) <= rho:
            a, ub = mid, um
        else:
            b = mid
    sigma = _r4(math.exp(a))
    return rec | {"sigma": sigma, "gains": scaled_gains(gains, sigma, ks_floor),
                  "utilization": [_r4(v) for v in ub], "why": None}


def _run(container: dict) -> dict:
    """One run's metrics (benchmarks.tune.study.run_metrics: a failure is a result)."""
    from benchmarks.tune.study import run_metrics

    return run_metrics(container)


def with_set(container: dict, gains: dict, f_zero: bool) -> dict:
    from benchmarks.tune.study import with_gains

    c = with_gains(container, gains, name="plant_gains")
    if f_zero:
        c["disturbance"] = dict(c["disturbance"], name="none", kind="none", value=0.0)
    return c


def judge(law: str, at_f: dict, at_0: dict, ref: dict) -> list[str]:
    """Steps 2-4: the reasons a set is infeasible (empty: feasible)."""
    from benchmarks.tune.study import score

    why = []
    for label, m in (("at f", at_f), ("at f = 0", at_0)):
        if m.get("status") != "ok":
            why.append(f"{label}: run {m.get('status')} ({m.get('message', '')})")
    p0, ss = at_0.get("initial_pos_cm"), at_0.get("pos_mean_cm")
    if isinstance(p0, float) and isinstance(ss, float) and ss > p0:
        why.append(f"loses control at f = 0: ends at {ss:.3g} cm > initial {p0:.3g} cm"
                   + (f" ({at_0['cause'].split('; ', 1)[-1]})" if at_0.get("cause") else ""))
    if law in SLIDING:
        neg = {k[len("sliding_margin_"):]: v for k, v in at_f.items()
               if k.startswith("sliding_margin_") and not k.endswith("_t")
               and isinstance(v, float) and v < 0}
        if neg:
            why.append("sliding condition violated in the run: " + ", ".join(
                f"{t} {v:.3g}" for t, v in neg.items()))
    if law != "standard":
        s = score(at_f, ref, _BUDGET)
        for g in ("thrusters", "joints"):
            r = s[f"energy_ratio_{g}"]
            if not r <= 1.0:
                why.append(f"energy_{g} {r:.3g} x the reference's (> 1)")
            sat, lim = at_f.get(f"saturated_fraction_{g}"), s[f"saturation_limit_{g}"]
            if isinstance(sat, float) and sat > lim:
                why.append(f"saturated_fraction_{g} {sat:.3g} > {lim:.3g}")
    return why


def _fmt_gain(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt_gain(a) for a in v) + "]"
    # positional (no exponent: YAML 1.1 reads "1e+04" as a string), 4 significant digits
    return np.format_float_positional(float(f"{float(v):.4g}"), trim="-")


def write_gain_set(law: str, name: str, gains: dict, comment: str,
                   conf_dir: Path = ROOT / "conf") -> Path:
    """Replace gain set ``name`` of ``conf_dir``/controller/<law>.yaml (or add it after
    ``paper``)."""
    path = Path(conf_dir) / "controller" / f"{law}.yaml"
    text = path.read_text()
    block = (f"  {name}:  # {comment}\n"
             + "".join(f"    {k}: {_fmt_gain(gains[k])}\n" for k in ("kp", "kd", "ks")))
    pat = re.compile(rf"^  {re.escape(name)}:.*\n(?:    .*\n)*", re.M)
    if pat.search(text):
        text = pat.sub(lambda _: block, text, count=1)
    else:
        anchor = re.compile(r"^  paper:.*\n(?:    .*\n)*", re.M).search(text)
        text = text[:anchor.end()] + block + text[anchor.end():]
    path.write_text(text)
    return path


def _pool_map(fn, items, jobs: int) -> list:
    if jobs <= 1:
        return [fn(i) for i in items]
    import multiprocessing as mp

    with ProcessPoolExecutor(jobs, mp_context=mp.get_context("spawn")) as ex:
        return list(ex.map(fn, items))


def _keep(m: dict) -> dict:
    out = {k: m.get(k) for k in _KEEP if k in m}
    out.update({k: v for k, v in m.items() if k.startswith("sliding_margin_")})
    return out


def procedure(plant: str, scenario: str, extra: list[str], jobs: int,
              iterations: int, rho: float | None = None) -> dict:
    """Steps 1-4 for every law of :data:`LAWS`: the record written to the JSON file."""
    base = [f"plant={plant}", f"scenario={scenario}", *extra]
    cont = {law: _compose([*base, f"controller={law}"]) for law in LAWS}
    gains, start, cap, floors = {}, {}, {}, {}
    for law in LAWS:
        g = start_gains(cont[law], law)
        if law in SLIDING:
            _, _, mg = start_state(with_set(cont[law], g, False))
            floors[law] = sliding_floor(mg, [np.zeros_like(np.asarray(k, dtype=float)).tolist()
                                             for k in g["ks"]])
            g = dict(g, ks=sliding_floor(mg, g["ks"]))
        if rho is None:  # measured, not applied
            cap[law] = {"rho": None, "utilization_uncapped": [
                _r4(v) for v in start_utilization(cont[law], g)], "why": None, "gains": g}
        else:
            cap[law] = authority_cap(cont[law], g, floors.get(law), rho)
        g = cap[law]["gains"]
        if law in SLIDING:
            _, _, mg = start_state(with_set(cont[law], g, False))
            start[law] = {r["task"]: r["margin"] for r in mg if r["rank"]}
        gains[law] = g
    todo = [(law, z) for law in LAWS for z in (False, True)]
    res = dict(zip(todo, _pool_map(_run, [with_set(cont[law], gains[law], z) for law, z in todo],
                                   jobs), strict=True))
    for _ in range(iterations):
        redo = []
        for law in SLIDING:
            m = res[(law, False)]
            _, _, mg = start_state(with_set(cont[law], gains[law], False))
            ks, any_neg = raise_for_run_margins(mg, gains[law]["ks"], m)
            if any_neg:
                gains[law] = dict(gains[law], ks=ks)
                redo += [(law, False), (law, True)]
        if not redo:
            break
        new = _pool_map(_run, [with_set(cont[law], gains[law], z) for law, z in redo], jobs)
        res.update(dict(zip(redo, new, strict=True)))
    ref = res[("standard", False)]
    laws = {}
    for law in LAWS:
        why = judge(law, res[(law, False)], res[(law, True)], ref)
        if cap[law]["why"]:
            why.insert(0, cap[law]["why"])
        elif rho is not None and gains[law] is not cap[law]["gains"]:  # run-corrected K'_s
            u = start_utilization(cont[law], gains[law])
            cap[law]["utilization_final"] = [_r4(v) for v in u]
            if np.max(u) > cap[law]["rho"]:
                why.insert(0, f"authority cap: the run-corrected K'_s needs {np.max(u):.3g} "
                              f"of DoF {int(np.argmax(u))}'s authority at the start "
                              f"(> {cap[law]['rho']})")
        laws[law] = {"gains": gains[law], "verdict": "feasible" if not why else
                     "infeasible: " + "; ".join(why), "reasons": why,
                     "start_margins": start.get(law),
                     "authority_cap": {k: v for k, v in cap[law].items() if k != "gains"},
                     "at_f": _keep(res[(law, False)]),
                     "at_f0": _keep(res[(law, True)])}
    return {"plant": plant, "scenario": scenario, "overrides": extra, "margin": MARGIN,
            "authority_fraction": rho, "budget": _BUDGET, "reference": "standard",
            "laws": laws}


def _jsonable(o):
    if isinstance(o, dict):
        return {k: _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, np.generic):
        return o.item()
    return o


def main(argv: list[str] | None = None) -> int:
    from benchmarks.run import error_message
    from vmsctl import provenance
    from vmsctl.errors import VmsctlError

    ap = argparse.ArgumentParser(prog="python -m benchmarks.plant_gains",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("overrides", nargs="*", help="plant=NAME [scenario=S] [key=value ...]")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2)")
    ap.add_argument("--iterations", type=int, default=1,
                    help="sliding-margin corrections after the first run (default 1)")
    ap.add_argument("--no-write", action="store_true", help="do not write conf/controller")
    ap.add_argument("--authority-cap", type=float, default=None, metavar="RHO",
                    help="step 2b: cap the start command at RHO x each DoF's authority "
                         f"(0 < RHO <= 1, e.g. {AUTHORITY_FRACTION}); writes set NAME_capped")
    a = ap.parse_args(argv)
    plant = next((o.split("=", 1)[1] for o in a.overrides if o.startswith("plant=")), None)
    if plant is None:
        print("vmsctl: error: plant is required (plant=uvms, plant=space, ...)",
              file=sys.stderr)
        return 2
    scenario = next((o.split("=", 1)[1] for o in a.overrides if o.startswith("scenario=")),
                    f"{plant}_short")
    extra = [o for o in a.overrides if not o.startswith(("plant=", "scenario="))]
    rho = a.authority_cap
    if rho is not None and not (math.isfinite(rho) and 0.0 < rho <= 1.0):
        print(f"vmsctl: error: --authority-cap={rho} is invalid: expected a fraction in (0, 1]",
              file=sys.stderr)
        return 2
    name = plant if rho is None else f"{plant}_capped"
    try:
        rec = procedure(plant, scenario, extra, a.jobs, a.iterations, rho)
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # Hydra's composition errors (unknown group or key)
        if type(exc).__module__.startswith(("hydra", "omegaconf")):
            from benchmarks.run import describe_hydra_error

            print(f"vmsctl: error: {describe_hydra_error(exc, a.overrides)}", file=sys.stderr)
            return 2
        raise
    rec["provenance"] = {"git": provenance.git_info(), "versions": provenance.versions()}
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    out = OUT_DIR / f"{name}.json"
    out.write_text(json.dumps(_jsonable(rec), indent=1) + "\n")
    for law, r in rec["laws"].items():
        f, z = r["at_f"], r["at_f0"]
        print(f"{law:13s} {r['verdict']}\n  at f: pos {f.get('pos_mean_cm')} cm, ori "
              f"{f.get('ori_mean')}; at f = 0: pos {z.get('pos_mean_cm')} cm (initial "
              f"{z.get('initial_pos_cm')})")
        if not a.no_write:
            cap = "" if rho is None else f" --authority-cap {rho}"
            write_gain_set(law, name, r["gains"],
                           f"benchmarks.plant_gains plant={plant} scenario={scenario}{cap} "
                           f"(benchmarks/plant_gains/{name}.json): {r['verdict'][:70]}")
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
