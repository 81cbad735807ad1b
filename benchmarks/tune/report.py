"""The files a tuning study (:mod:`benchmarks.tune.study`) leaves in ``tune.dir``.

- ``trials.csv``: one row per trial (every Optuna state): ``number, state`` (Optuna's:
  COMPLETE, FAIL for a trial of a killed worker, RUNNING, WAITING), ``status`` (the run's: ok,
  diverged, failed), ``feasible, objective, error, violation``, the energy ratios to the
  reference and the saturation limits, the gains, ``retry_of`` (the trial a re-queued one
  repeats), ``worker``, then the run's metrics under their metrics.json names
  (``pos_mean_cm``, ``ori_mean``, ``energy_thrusters``, ``saturated_fraction_joints``, ...);
  all but :data:`PROCESS_COLUMNS` (pid, wall time, real-time factor) are the same for any
  ``tune.n_jobs``;
- ``best.yaml``: the best feasible trial's gains as a gain set (``gain_sets.tuned``) with its
  provenance (plant, scenario, overrides, reference law and its metrics, budgets, space,
  objective, trials, seed, sampler, Optuna version, commit) and the ``benchmarks.run`` command
  that reproduces it; where no trial is feasible, the least infeasible one, marked
  ``feasible: false``;
- ``objective.png``: the objective of every trial vs its number (feasible / infeasible /
  diverged) with the running best, and the paper's gains' objective as a line;
- ``pareto.png``: error vs input energy (the larger of the thruster and joint energy ratios to
  the reference) of every run, the budget as a line, the feasible Pareto front, and the
  reference law and the paper's gains marked.

``python -m benchmarks.tune_report DIR [DIR ...]`` prints the studies' ``best.yaml`` files (one
per DIR, e.g. ``benchmarks/tuned/*``) as one markdown table: per plant and law the composed
(paper / plant) gains and the tuned ones side by side (:func:`summary_markdown`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pandas as pd
import yaml

from benchmarks import run as brun
from benchmarks.run import format_number
from vmsctl import provenance
from vmsctl.jobs.compose import one_line

__all__ = ["PROCESS_COLUMNS", "trials_frame", "best_row", "write_outputs", "pareto_front",
           "reproduce_command", "summary_rows", "summary_markdown", "main"]

#: trials.csv columns that depend on the process and the machine's load, not on the study:
#: the rest of trials.csv is the same for any ``tune.n_jobs`` (benchmarks.tune.study, batches)
PROCESS_COLUMNS = ("worker_pid", "wall_time", "rtf", "first_step_s")
_SCORE_COLS = ("objective", "error", "feasible", "violation", "energy_ratio_thrusters",
               "energy_ratio_joints", "saturation_limit_thrusters", "saturation_limit_joints")


def trials_frame(study) -> pd.DataFrame:
    """One row per trial of ``study`` (see the module docstring)."""
    from benchmarks.tune.objective import SCALE

    rows = []
    for tr in study.get_trials(deepcopy=False):
        ua = tr.user_attrs
        m, s, g = ua.get("metrics") or {}, ua.get("score") or {}, ua.get("gains") or {}
        row = {"number": tr.number, "state": tr.state.name, "status": m.get("status")}
        row.update({k: s.get(k) for k in _SCORE_COLS})
        row.update(g)  # the gain set it ran (per-task gains as lists)
        row.update({k: _round(v) for k, v in tr.params.items()
                    if k.endswith(SCALE) or k not in row})  # searched factors; not yet run
        w = ua.get("worker") or {}
        row.update(retry_of=ua.get("retry_of"), enqueued=ua.get("enqueued"),
                   worker=w.get("index"),
                   worker_pid=w.get("pid"))
        row.update({k: v for k, v in m.items() if k not in ("status",)})
        rows.append(row)
    return pd.DataFrame(rows)


def _round(v):
    """A suggested gain as the trial ran it (4 significant digits, benchmarks.tune.study)."""
    return float(f"{v:.4g}") if isinstance(v, float) else v


def best_row(df: pd.DataFrame) -> pd.Series | None:
    """The feasible COMPLETE trial of least error, else the COMPLETE one of least objective."""
    done = df[df["state"] == "COMPLETE"] if len(df) else df
    if not len(done):
        return None
    feas = done[done["feasible"].astype(bool)]
    pick = feas.loc[feas["error"].idxmin()] if len(feas) else done.loc[done["objective"].idxmin()]
    return pick


def pareto_front(x, y) -> list[int]:
    """Indices of the points not dominated in (x, y), both minimised, sorted by x."""
    pts = sorted((xi, yi, i) for i, (xi, yi) in enumerate(zip(x, y, strict=True))
                 if math.isfinite(xi) and math.isfinite(yi))
    front, best = [], math.inf
    for _xi, yi, i in pts:
        if yi < best:
            front.append(i)
            best = yi
    return front


def _override_key(tok: str) -> str:
    return tok.split("=", 1)[0].lstrip("+~")


def reproduce_command(exp_overrides: list[str], gains: dict, name: str = "tuned") -> str:
    """The ``benchmarks.run`` command of the same experiment with ``gains`` as gain set."""
    from benchmarks.tune.objective import GAINS

    keep = [o for o in exp_overrides if _override_key(o) not in
            (*(f"controller.{g}" for g in GAINS), "controller.gain_set")
            and not _override_key(o).startswith("controller.gain_sets")]
    gs = ",".join(f"{k}:{v:g}" if isinstance(v, (int, float)) else f"{k}:{_hydra_list(v)}"
                  for k, v in gains.items())
    return " ".join(["python -m benchmarks.run", *keep,
                     f"'+controller.gain_sets.{name}={{{gs}}}'", f"controller.gain_set={name}"])


def _hydra_list(v) -> str:
    """A (nested) list of numbers in Hydra's override grammar, each number as ``%g``."""
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_hydra_list(x) for x in v) + "]"
    return f"{v:g}"


def _metric_subset(m: dict) -> dict:
    """The gate's metrics (benchmarks.gate.regress) and the budgets' inputs of one run."""
    from benchmarks.gate.regress import DEFAULT_TOLERANCES

    keys = ("status", *DEFAULT_TOLERANCES, "saturated_fraction_thrusters",
            "saturated_fraction_joints")
    return {k: provenance._jsonable(_plain(m.get(k))) for k in dict.fromkeys(keys)
            if k in m}


def _plain(x):
    """numpy scalars -> Python (yaml.safe_dump)."""
    if hasattr(x, "item"):
        return x.item()
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _best_yaml(best, df, t, container, exp_over, ref_container, ref, paper, identity) -> dict:
    import optuna

    from benchmarks.tune.objective import (
        budget_overrides,
        feasibility_text,
        score,
        set_gains,
        set_of,
    )

    law = container["controller"]["name"]
    gains = {g: _plain(best[g]) for g in set_gains(container["controller"])}
    n = df["state"].value_counts().to_dict() if len(df) else {}
    ps = score(paper, ref, t)
    git = provenance.git_info() or {}
    return _plain({
        "controller": law,
        "gain_sets": {"tuned": gains},
        "feasible": bool(best["feasible"]),
        "objective": {
            "value": best["objective"], "error": best["error"],
            "definition": (f"error = {t.pos_weight:g} * pos_mean_cm / ref + "
                           f"{1 - t.pos_weight:g} * ori_mean / ref (steady state after "
                           f"{container['scenario']['transient']:g} s); feasible: "
                           f"{feasibility_text(t)}; infeasible: error + {t.penalty:g} * "
                           f"(1 + violation); diverged/failed: {10 * t.penalty:g}"),
        },
        "metrics": _metric_subset(best.to_dict()),
        "trial": int(best["number"]),
        "searched": {k: _plain(best[k]) for k in t.space},  # the trial's parameters
        "paper_gains": {"gain_set": container["controller"]["gain_set"],
                        "gains": set_of(container["controller"]),
                        "objective": ps["objective"], "error": ps["error"],
                        "feasible": ps["feasible"], "metrics": _metric_subset(paper)},
        "reference": {"law": t.reference, "gain_set": t.reference_gain_set,
                      "gains": set_of(ref_container["controller"]),
                      "metrics": _metric_subset(ref)},
        "budgets": {"rule": "override" if budget_overrides(t) else "fairness",
                    "energy": t.energy_budget, "saturation": t.saturation_budget,
                    "saturation_floor": t.saturation_floor,
                    "saturation_margin": t.saturation_margin,
                    "overrides": {f"tune.{k}": v for k, v in budget_overrides(t).items()}},
        "space": {k: list(v) for k, v in t.space.items()},
        "plant": container["plant"]["name"],
        "scenario": {k: container["scenario"][k] for k in ("name", "duration", "transient")},
        "overrides": list(exp_over),
        "reproduce": reproduce_command(exp_over, gains),
        "study": {"name": t.study_name, "storage": t.storage or "study.journal",
                  "trials": {k: int(v) for k, v in n.items()}, "n_trials": t.n_trials,
                  "n_jobs": t.n_jobs, "batch_size": t.batch_size, "seed": t.seed,
                  "identity": identity,
                  "sampler": f"TPESampler(multivariate=True, n_startup_trials="
                             f"{t.startup_trials}, constant_liar=True), seeded per "
                             "proposal with (seed, complete trials, worker offset, place in "
                             f"the batch); batches of {t.batch_size} told in trial order",
                  "optuna": optuna.__version__},
        "provenance": {"commit": git.get("commit"), "dirty": git.get("dirty"),
                       "untracked": git.get("untracked"),
                       "config_sha256": provenance.config_hash(container),
                       "code_sha256": provenance.code_hash(),
                       "mjcf_sha256": provenance.mjcf_hash(container),
                       "versions": provenance.versions()},
    })


def _plots(df: pd.DataFrame, out: Path, t, ref: dict, paper: dict, best) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from benchmarks.tune.objective import score

    done = df[df["state"] == "COMPLETE"].sort_values("number")
    law = t.study_name or out.name
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ok = done["status"] == "ok"
    feas = done["feasible"].astype(bool)
    for mask, style, label in ((feas, dict(c="C0"), "feasible"),
                               (ok & ~feas, dict(c="C1"), "infeasible (penalised)"),
                               (~ok, dict(c="C3", marker="x"), "diverged / failed")):
        if mask.any():
            ax.scatter(done["number"][mask], done["objective"][mask], s=14, label=label, **style)
    if len(done):
        ax.plot(done["number"], done["objective"].cummin(), c="k", lw=1, label="best so far")
    ps = score(paper, ref, t)
    if math.isfinite(ps["objective"]):
        ax.axhline(ps["objective"], c="C2", ls="--", lw=1, label="paper's gains")
    ax.axhline(1.0, c="0.5", ls=":", lw=1, label="reference (error 1)")
    ax.set_yscale("log")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # trials are whole numbers
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.set_title(f"{law}: objective vs trial", fontsize=9)
    ax.legend(fontsize=7)
    brun_fig(fig, out / "objective.png")

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    okd = done[ok]
    x = okd[["energy_ratio_thrusters", "energy_ratio_joints"]].max(axis=1).astype(float)
    y = okd["error"].astype(float)
    f_ok = okd["feasible"].astype(bool)
    ax.scatter(x[f_ok], y[f_ok], s=14, c="C0", label="feasible trials")
    ax.scatter(x[~f_ok], y[~f_ok], s=14, c="C1", label="infeasible trials")
    sat_ok = okd["saturated_fraction_thrusters"].astype(float) <= okd[
        "saturation_limit_thrusters"].astype(float)
    sat_ok &= okd["saturated_fraction_joints"].astype(float) <= okd[
        "saturation_limit_joints"].astype(float)
    idx = pareto_front(list(x[sat_ok]), list(y[sat_ok]))
    if idx:
        ax.plot(x[sat_ok].iloc[idx], y[sat_ok].iloc[idx], c="k", lw=1.6, drawstyle="steps-post",
                marker="s", ms=6, mfc="none", mew=1.2, zorder=4,  # seen over the points,
                label="Pareto front (within the saturation budget)")  # even one of them
    ax.axvline(t.energy_budget, c="0.5", ls="--", lw=1, label="energy budget")
    ax.scatter([1.0], [1.0], marker="*", s=120, c="C3", label=f"reference ({t.reference})",
               zorder=5)
    px = max(ps.get("energy_ratio_thrusters", math.nan), ps.get("energy_ratio_joints", math.nan))
    if math.isfinite(px) and math.isfinite(ps["error"]):
        ax.scatter([px], [ps["error"]], marker="D", s=50, c="C2", label="paper's gains",
                   zorder=5)
    if best is not None and best["status"] == "ok":
        bx = max(float(best["energy_ratio_thrusters"]), float(best["energy_ratio_joints"]))
        ax.scatter([bx], [float(best["error"])], marker="o", s=80, facecolors="none",
                   edgecolors="k", label="best.yaml", zorder=6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        _plain_log_ticks(axis)
    ax.set_xlabel("input energy / reference's (max of thrusters, joints)")
    ax.set_ylabel("error (reference = 1)")
    ax.set_title(f"{law}: error vs energy", fontsize=9)
    ax.legend(fontsize=7)
    brun_fig(fig, out / "pareto.png")


def _plain_log_ticks(axis) -> None:
    """A log axis labelled in plain numbers at 1, 2, 5 x 10^k (at least two labels where the
    data span less than two such steps: then evenly spaced ones), none at minor ticks."""
    from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

    lo, hi = sorted(axis.get_view_interval())
    if lo > 0 and hi / lo < 2.5:
        axis.set_major_locator(MaxNLocator(nbins=5))
    else:
        axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def brun_fig(fig, path: Path) -> None:
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    brun.write_atomic(path, buf.getvalue())


def write_outputs(out: Path, t, container, exp_over, ref_container, ref, paper, identity,
                  wall: float) -> str:
    """Write trials.csv, best.yaml and the plots into ``out``; return a summary line."""
    from benchmarks.tune.objective import open_study

    study = open_study(t, out, identity)
    df = trials_frame(study)
    brun.write_atomic(out / "trials.csv", df.to_csv(index=False).encode())
    best = best_row(df)
    law = container["controller"]["name"]
    if best is None:
        return f"[tune {law}] no COMPLETE trial yet -> {out}"
    doc = _best_yaml(best, df, t, container, exp_over, ref_container, ref, paper, identity)
    text = (f"# best gains of {law} on {doc['plant']} ({doc['scenario']['name']}), "
            f"benchmarks.tune; reproduce:\n#   {doc['reproduce']}\n")
    text += yaml.safe_dump(doc, sort_keys=False, width=100)
    brun.write_atomic(out / "best.yaml", text.encode())
    if t.plots:
        _plots(df, out, dataclasses.replace(t), ref, paper, best)
    n_ok = int((df["state"] == "COMPLETE").sum())
    return (f"[tune {law}] {n_ok} complete trials ({len(df)} in the study), best trial "
            f"{int(best['number'])}: {one_line(format_number(best['objective'], '.4g'))} "
            f"({'feasible' if best['feasible'] else 'INFEASIBLE'}), gains "
            f"{doc['gain_sets']['tuned']}; paper's gains: {doc['paper_gains']['objective']:.4g}"
            f" ({'feasible' if doc['paper_gains']['feasible'] else 'infeasible'}); "
            f"wall {wall:.1f} s -> {out}/best.yaml")


# ---------------------------------------------------------------------------- summary
_LAW_LABEL = {"standard": "(12) standard", "hydrodynamic": "(13) hydrodynamic", "smc": "(14) SMC",
              "csma": "(16) CSMA"}


def _gains_cell(gains: dict, searched: dict | None) -> str:
    """Scalar gains as ``k=v``; a per-task vector by its searched factor (``kd x1.87``)."""
    out = []
    for g, v in gains.items():
        if isinstance(v, (int, float)):
            if v or g not in ("ks", "k3"):
                out.append(f"{g} {v:.4g}")
        elif searched and f"{g}_scale" in searched:
            out.append(f"{g} x{searched[g + '_scale']:.4g}")
        elif any(_flat(v)):  # a per-task vector as configured (a zero one is left out)
            out.append(f"{g} (set)")
    return ", ".join(out)


def _flat(v) -> list:
    return [x for item in v for x in _flat(item)] if isinstance(v, (list, tuple)) else [v]


def summary_rows(best_files: list[Path]) -> list[dict]:
    """Two rows per study (the composed gains, the tuned ones) from its ``best.yaml``."""
    rows = []
    for f in best_files:
        d = yaml.safe_load(Path(f).read_text())
        ref = d["reference"]["metrics"]
        for which, m, gains, feas, err, searched in (
                (d["paper_gains"]["gain_set"], d["paper_gains"]["metrics"],
                 d["paper_gains"]["gains"], d["paper_gains"]["feasible"],
                 d["paper_gains"]["error"], None),
                ("tuned", d["metrics"], d["gain_sets"]["tuned"], d["feasible"],
                 d["objective"]["error"], d.get("searched"))):
            rows.append({
                "plant": d["plant"], "controller": d["controller"],
                "law": _LAW_LABEL.get(d["controller"], d["controller"]),
                "gains": which, "values": _gains_cell(gains, searched),
                "pos_mean_cm": m.get("pos_mean_cm"), "pos_max_cm": m.get("pos_max_cm"),
                "ori_mean": m.get("ori_mean"),
                "energy_x_ref": tuple(m.get(f"energy_{g}", math.nan) / ref[f"energy_{g}"]
                                      for g in ("thrusters", "joints")),
                "saturation": tuple(m.get(f"saturated_fraction_{g}", math.nan)
                                    for g in ("thrusters", "joints")),
                "feasible": bool(feas), "error": err, "trial": d["trial"],
                "n_trials": d["study"]["trials"].get("COMPLETE")})
    order = {**{p: i for i, p in enumerate(("aiauv", "uvms", "space"))}}
    laws = list(_LAW_LABEL.values())
    rows.sort(key=lambda r: (order.get(r["plant"], 9), r["plant"],
                             laws.index(r["law"]) if r["law"] in laws else 9, r["law"]))
    return rows


def summary_markdown(best_files: list[Path]) -> str:
    """:func:`summary_rows` as a markdown table."""
    def f(v, spec):
        return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else \
            format(v, spec)

    lines = ["| plant | law | gains | values | pos mean / max cm | ori mean | energy x (12) thr / "
             "jnt | saturated thr / jnt | feasible | error (12)=1 |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary_rows(best_files):
        lines.append(
            f"| {r['plant']} | {r['law']} | {r['gains']} | {r['values']} | "
            f"{f(r['pos_mean_cm'], '.3f')} / {f(r['pos_max_cm'], '.3f')} | "
            f"{f(r['ori_mean'], '.3g')} | {f(r['energy_x_ref'][0], '.2f')} / "
            f"{f(r['energy_x_ref'][1], '.2f')} | {f(r['saturation'][0], '.3f')} / "
            f"{f(r['saturation'][1], '.3f')} | {'yes' if r['feasible'] else '**no**'} | "
            f"{f(r['error'], '.3g')} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import sys

    dirs = list(sys.argv[1:] if argv is None else argv)
    files = [Path(d) / "best.yaml" for d in dirs]
    missing = [str(p) for p in files if not p.is_file()]
    if not dirs or missing:
        print(f"vmsctl: error: ConfigError: DIR={' '.join(missing) or None} is invalid: "
              "expected study directories holding a best.yaml (benchmarks.tune's tune.dir)",
              file=sys.stderr)
        return 2
    print(summary_markdown(files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
