"""Gains that meet each law's conditions on a plant: ``python -m benchmarks.plant_gains
plant=NAME [scenario=S] [--jobs N] [--no-write] [overrides]`` (issue 26, item 3; procedure and
measured tables: docs/disturbances-and-gains.md).

The procedure, for the Table 1 laws (standard (12), hydrodynamic (13), SMC (14), CSMA (16)) on
``plant=NAME`` in scenario ``S`` (default ``NAME_short``, the plant's CI scenario, with the
disturbance that scenario composes: on the UVMS and the space plant f_i = 0.1 x the
authority of DoF i, :mod:`vmsctl.authority`):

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
3. **Budget.** The reference is (12) with its step-1 gains at the scenario's f. A set is
   *inside the budget* when, for thrusters and joints each, its energy proxy is at most the
   reference's and its saturated fraction at most max(the reference's,
   :data:`SATURATION_FLOOR`) (:func:`benchmarks.tune.score` with budgets 1.0: the fairness rule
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

__all__ = ["MARGIN", "SATURATION_FLOOR", "LAWS", "start_gains", "start_state", "with_set",
           "sliding_floor", "raise_for_run_margins", "judge", "recorded_verdict",
           "write_gain_set", "main"]

ROOT = Path(__file__).resolve().parent.parent
OUT_DIR = ROOT / "benchmarks" / "plant_gains"
#: relative margin of the sliding condition: K'_s >= (1 + MARGIN) |Jbar_i^+T f|
MARGIN = 0.25
#: saturated-fraction floor of the budget (a reference that never saturates allows 1 %)
SATURATION_FLOOR = 0.01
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
    from benchmarks.tune import compose_experiment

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


def recorded_verdict(plant: str, law: str, out_dir: Path = OUT_DIR) -> str | None:
    """The verdict the procedure recorded for ``law`` on ``plant``
    (``benchmarks/plant_gains/<plant>.json``), or None where there is no record."""
    try:
        rec = json.loads((Path(out_dir) / f"{plant}.json").read_text())
        return str(rec["laws"][law]["verdict"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _run(container: dict) -> dict:
    """One run's metrics (benchmarks.tune.run_metrics: a failure is a result)."""
    from benchmarks.tune import run_metrics

    return run_metrics(container)


def with_set(container: dict, gains: dict, f_zero: bool) -> dict:
    from benchmarks.tune import with_gains

    c = with_gains(container, gains, name="plant_gains")
    if f_zero:
        c["disturbance"] = dict(c["disturbance"], name="none", kind="none", value=0.0)
    return c


def judge(law: str, at_f: dict, at_0: dict, ref: dict) -> list[str]:
    """Steps 2-4: the reasons a set is infeasible (empty: feasible)."""
    from benchmarks.tune import score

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
              iterations: int) -> dict:
    """Steps 1-4 for every law of :data:`LAWS`: the record written to the JSON file."""
    base = [f"plant={plant}", f"scenario={scenario}", *extra]
    cont = {law: _compose([*base, f"controller={law}"]) for law in LAWS}
    gains, start = {}, {}
    for law in LAWS:
        g = start_gains(cont[law], law)
        if law in SLIDING:
            _, _, mg = start_state(with_set(cont[law], g, False))
            g = dict(g, ks=sliding_floor(mg, g["ks"]))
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
        laws[law] = {"gains": gains[law], "verdict": "feasible" if not why else
                     "infeasible: " + "; ".join(why), "reasons": why,
                     "start_margins": start.get(law), "at_f": _keep(res[(law, False)]),
                     "at_f0": _keep(res[(law, True)])}
    return {"plant": plant, "scenario": scenario, "overrides": extra, "margin": MARGIN,
            "budget": _BUDGET, "reference": "standard", "laws": laws}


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
    a = ap.parse_args(argv)
    plant = next((o.split("=", 1)[1] for o in a.overrides if o.startswith("plant=")), None)
    if plant is None:
        print("vmsctl: error: plant is required (plant=uvms, plant=space, ...)",
              file=sys.stderr)
        return 2
    scenario = next((o.split("=", 1)[1] for o in a.overrides if o.startswith("scenario=")),
                    f"{plant}_short")
    extra = [o for o in a.overrides if not o.startswith(("plant=", "scenario="))]
    try:
        rec = procedure(plant, scenario, extra, a.jobs, a.iterations)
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
    out = OUT_DIR / f"{plant}.json"
    out.write_text(json.dumps(_jsonable(rec), indent=1) + "\n")
    for law, r in rec["laws"].items():
        f, z = r["at_f"], r["at_f0"]
        print(f"{law:13s} {r['verdict']}\n  at f: pos {f.get('pos_mean_cm')} cm, ori "
              f"{f.get('ori_mean')}; at f = 0: pos {z.get('pos_mean_cm')} cm (initial "
              f"{z.get('initial_pos_cm')})")
        if not a.no_write:
            write_gain_set(law, plant, r["gains"],
                           f"benchmarks.plant_gains plant={plant} scenario={scenario} "
                           f"(benchmarks/plant_gains/{plant}.json): {r['verdict'][:70]}")
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
