"""Is a scenario degenerate? ``python -m benchmarks.tune.scenario_check DIR [DIR ...]`` (issue 26,
"Done when"; docs/space-scenario.md).

A scenario measures the controllers only where a law can win it. Issue 26 states when a plant's
scenario is *not degenerate*, for every run of a Table 2 sweep on it:

- **authority**: every component of the disturbance is at most :data:`AUTHORITY_BOUND` (0.5)
  of its degree of freedom's authority (:func:`benchmarks.doctor.authority_rows`, the
  doctor's f_i / a_i at the start state);
- **joints**: no joint pinned at its range limit in the steady state: the run's
  ``joint_limit_fraction`` (the largest share of the steady state's samples any joint spends
  at a limit, :mod:`vmsctl.health`) at most the run's own ``warnings.joint_pinned``, and no
  joint at a limit at the end (``joints_at_limit``);
- **saturation**: no actuator group (thrusters, joint motors) saturated more than
  :data:`SATURATION_BOUND` (25 %) of the steady state: the share of the group's
  (sample, actuator) entries at a limit for t >= the scenario's transient, from the run's
  ``sat_<actuator>`` flags in ``timeseries.csv.gz`` (the recorder's
  ``saturated_fraction_<group>`` restricted to the steady state);
- **orientation**: the steady-state mean ee orientation error at most :data:`ORI_BOUND_RAD`
  (0.3 rad), as the angle 2 asin(ori_mean) (``ori_mean`` is the mean norm of the error
  quaternion's vector part, sin(theta / 2); :func:`vmsctl.health.orientation_angle`).

Each run gets one row with every number and ``pass`` or the criteria it fails; a run that did
not end ``ok`` fails. Exit 0 when every run passes, 1 when one fails, 2 on bad input (a
missing directory, no job in it).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["AUTHORITY_BOUND", "SATURATION_BOUND", "ORI_BOUND_RAD", "steady_saturation",
           "authority_ratio", "check_job", "check_dirs", "markdown", "main"]

#: the largest f_i / a_i of a scenario that is not degenerate (issue 26)
AUTHORITY_BOUND = 0.5
#: the largest steady-state saturated share of an actuator group (issue 26)
SATURATION_BOUND = 0.25
#: the largest steady-state mean ee orientation error, rad (issue 26)
ORI_BOUND_RAD = 0.3

COLUMNS = ("plant", "scenario", "law", "disturbance", "status", "pos_mean_cm", "ori_mean",
           "ori_rad", "f_over_a", "sat_ss_thrusters", "sat_ss_joints", "sat_ss_worst",
           "joint_limit_fraction", "joints_at_limit", "verdict")


def _get(d: dict, dotted: str, default=None):
    for k in dotted.split("."):
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def steady_saturation(job_dir: str | Path, transient: float,
                      groups: dict[str, list[str]]) -> dict[str, float]:
    """Per group (name -> actuator names): the share of the group's steady-state
    (t >= ``transient``) entries at a limit, from ``timeseries.csv.gz``'s ``sat_<actuator>``
    flags; ``worst``: the largest single actuator's share, as ``"<name> <share>"``. NaN (and
    ``""``) where the run recorded no time series."""
    path = Path(job_dir) / "timeseries.csv.gz"
    out: dict = {g: math.nan for g in groups} | {"worst": ""}
    if not path.is_file():
        return out
    ts = pd.read_csv(path, usecols=lambda c: c == "t" or c.startswith("sat_"))
    ss = ts["t"].to_numpy(dtype=float) >= transient - 1e-12
    if not ss.any():
        return out
    worst = (-1.0, "")
    for g, names in groups.items():
        cols = [f"sat_{n}" for n in names if f"sat_{n}" in ts.columns]
        if not cols:
            continue
        flags = ts.loc[ss, cols].to_numpy() != 0
        out[g] = float(flags.mean())
        per = flags.mean(axis=0)
        i = int(np.argmax(per))
        if per[i] > worst[0]:
            worst = (float(per[i]), f"{cols[i][4:]} {per[i]:.2f}")
    out["worst"] = worst[1]
    return out


def authority_ratio(overrides: dict) -> float:
    """The largest f_i / a_i of the disturbance of the run composed from ``overrides``
    (key -> value, as the job's ``.hydra/overrides.yaml``) at its start state (the doctor's
    :func:`benchmarks.doctor.authority_rows`)."""
    from benchmarks.doctor import authority_rows
    from benchmarks.tune.study import compose_experiment
    from vmsctl.jobs.compose import build_experiment

    exp = build_experiment(compose_experiment([f"{k}={v}" for k, v in overrides.items()]))
    return max((r["ratio"] for r in authority_rows(exp)), default=0.0)


def _groups(config: dict) -> dict[str, list[str]]:
    from vmsctl.plants.plant import Plant

    p = config["plant"]
    plant = Plant.load(p["mjcf"], p.get("ee_site", "ee"), p.get("base_site", "base"),
                       p.get("keyframe"))
    return {"thrusters": plant.names["thrusters"], "joints": plant.names["motors"]}


def check_job(job, ratio: float | None = None) -> dict:
    """The row of one job (:class:`benchmarks.sweep.jobs.Job`): its numbers and verdict.
    ``ratio``: the largest f_i / a_i where already known (it depends on the plant, scenario
    and disturbance only)."""
    c, m = job.config, job.metrics
    transient = float(_get(c, "scenario.transient", 0.0))
    sat = steady_saturation(job.dir, transient, _groups(c))
    ratio = authority_ratio(job.overrides) if ratio is None else ratio
    ori = m.get("ori_mean")
    ori_rad = (2.0 * math.asin(min(1.0, abs(ori))) if isinstance(ori, float)
               and math.isfinite(ori) else math.nan)
    jl = m.get("joint_limit_fraction")
    jl = float(jl) if isinstance(jl, int | float) else math.nan
    pinned_bound = float(_get(c, "warnings.joint_pinned", 0.2))
    at_end = list(m.get("joints_at_limit") or [])
    fails = []
    if m.get("status") != "ok":
        fails.append(f"status {m.get('status')}")
    if not ratio <= AUTHORITY_BOUND:
        fails.append(f"f/a {ratio:.3g} > {AUTHORITY_BOUND}")
    if (math.isfinite(jl) and jl > pinned_bound) or at_end:
        fails.append("joint pinned (" + (", ".join(at_end) or f"{jl:.2f} of the steady state")
                     + ")")
    for g in ("thrusters", "joints"):
        if not sat[g] <= SATURATION_BOUND:
            fails.append(f"{g} saturated {sat[g]:.2f} of the steady state > {SATURATION_BOUND}")
    if not ori_rad <= ORI_BOUND_RAD:
        fails.append(f"orientation {ori_rad:.3g} rad > {ORI_BOUND_RAD}")
    return {"plant": _get(c, "plant.name", "?"), "scenario": _get(c, "scenario.name", "?"),
            "law": job.controller, "disturbance": _get(c, "disturbance.name", "?"),
            "status": m.get("status"), "pos_mean_cm": m.get("pos_mean_cm"), "ori_mean": ori,
            "ori_rad": ori_rad, "f_over_a": ratio, "sat_ss_thrusters": sat["thrusters"],
            "sat_ss_joints": sat["joints"], "sat_ss_worst": sat["worst"],
            "joint_limit_fraction": jl, "joints_at_limit": ", ".join(at_end) or "none",
            "verdict": "pass" if not fails else "; ".join(fails)}


def check_dirs(dirs) -> pd.DataFrame:
    """One row per job of every sweep directory in ``dirs`` (:func:`check_job`); raises
    FileNotFoundError naming a directory that is missing or holds no job."""
    from benchmarks.sweep.jobs import load_jobs

    rows, ratios = [], {}
    for d in dirs:
        d = Path(d)
        jobs = load_jobs(d) if d.is_dir() else []
        if not jobs:
            raise FileNotFoundError(f"{d}: no job directory (expected a sweep's output dir)")
        for j in jobs:
            ov = {k: v for k, v in j.overrides.items() if not k.startswith("controller")}
            key = repr(sorted(ov.items()))
            if key not in ratios:
                ratios[key] = authority_ratio(ov)
            rows.append(check_job(j, ratios[key]))
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _fmt(v) -> str:
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def markdown(df: pd.DataFrame) -> str:
    """The rows as one Markdown table."""
    head = "| " + " | ".join(df.columns) + " |\n|" + "---|" * len(df.columns) + "\n"
    return head + "".join("| " + " | ".join(_fmt(v) for v in r) + " |\n"
                          for r in df.itertuples(index=False))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.tune.scenario_check",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="sweep output directories")
    ap.add_argument("--csv", default=None, help="also write the rows to this CSV file")
    a = ap.parse_args(argv)
    try:
        df = check_dirs(a.dirs)
    except FileNotFoundError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    print(markdown(df), end="")
    if a.csv:
        df.to_csv(a.csv, index=False)
    return 0 if (df["verdict"] == "pass").all() else 1


if __name__ == "__main__":
    sys.exit(main())
