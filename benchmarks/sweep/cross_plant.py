"""The cross-plant claims matrix: ``python -m benchmarks.cross_plant [--short] [--dir DIR]``.

One command runs the Table 2 sweep (the four laws of Table 1, ``experiment=cross_plant``) on
every shipped plant with its own scenario (:data:`PLANTS`), with the plant's gain set and with
its tuned set (``controller.gain_set=<plant.gain_set>,tuned``), at f = 0 (``disturbance=none``)
and at the scenario's f (the disturbance the configuration selects: no override), one Hydra
multirun per plant and f into ``DIR/<plant>/<f>/`` (each writes table2 and claims.{csv,md},
:mod:`benchmarks.sweep.claims`), then writes the results page (``--page``, default
``docs/results.md``): the claims matrix claims x {aiauv, uvms, space} x {plant gains, tuned
gains} x {f = 0, the scenario's f}, the failing claims with their numbers and measured causes,
and the steady-state errors of every run.

``--page-only DIR`` writes the page from an existing DIR without running anything. Extra
arguments after ``--`` go to every multirun (e.g. ``-- hydra/launcher=joblib``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

__all__ = ["PLANTS", "F_CASES", "GAINS", "cells", "run_matrix", "load_cells", "column_label",
           "refresh_claims", "matrix", "write_page", "main"]

ROOT = Path(__file__).resolve().parents[2]
#: plant -> (its scenario, its short scenario)
PLANTS = {"aiauv": ("paper", "short"), "uvms": ("uvms", "uvms_short"),
          "space": ("space", "space_short")}
#: f case -> (label, the overrides that make it)
F_CASES = {"f0": ("f = 0", ("disturbance=none",)), "f": ("scenario's f", ())}
#: gain column -> label
GAINS = {"plant": "plant gains", "tuned": "tuned gains"}


def plant_gain_set(plant: str) -> str:
    """``plant.gain_set`` of ``conf/plant/<plant>.yaml`` (``paper`` where it sets none)."""
    from omegaconf import OmegaConf

    return str(OmegaConf.load(ROOT / "conf" / "plant" / f"{plant}.yaml").get("gain_set",
                                                                              "paper"))


def cells(short: bool) -> list[tuple[str, str, list[str]]]:
    """(plant, f case, the multirun's overrides) per multirun of the matrix."""
    out = []
    for plant, scen in PLANTS.items():
        for f, (_, extra) in F_CASES.items():
            out.append((plant, f, ["experiment=cross_plant", f"plant={plant}",
                                   f"scenario={scen[1] if short else scen[0]}",
                                   f"controller.gain_set={plant_gain_set(plant)},tuned",
                                   *extra]))
    return out


def run_matrix(root: Path, short: bool, extra: list[str], timeout: float | None = None
               ) -> list[dict]:
    """Run every multirun of :func:`cells` into ``root/<plant>/<f>``; per multirun its
    overrides, return code and wall time (s)."""
    log = []
    for plant, f, ov in cells(short):
        out = root / plant / f
        cmd = [sys.executable, "-m", "benchmarks.run", "-m", *ov, *extra,
               f"hydra.sweep.dir={out}"]
        print(f"cross_plant: {plant}, {F_CASES[f][0]}: {' '.join(cmd[2:])}", flush=True)
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=ROOT, timeout=timeout,
                           env=dict(os.environ, PYTHONPATH=str(ROOT)))
        wall = time.perf_counter() - t0
        print(f"cross_plant: {plant}, {F_CASES[f][0]}: exit {r.returncode}, {wall:.0f} s",
              flush=True)
        log.append({"plant": plant, "f": f, "overrides": " ".join(ov), "rc": r.returncode,
                    "wall_s": wall})
    return log


# ---------------------------------------------------------------------------- the page
def load_cells(root: Path) -> pd.DataFrame:
    """Every cell's claims.csv under ``root`` with ``plant``, ``f`` and ``gains`` columns."""
    frames = []
    for plant in PLANTS:
        for f in F_CASES:
            p = root / plant / f / "claims.csv"
            if not p.is_file():
                continue
            df = pd.read_csv(p, keep_default_na=False, dtype=str)
            gs = df.get("controller.gain_set", pd.Series([""] * len(df)))
            df["gains"] = ["tuned" if g == "tuned" else "plant" for g in gs]
            df["plant"], df["f"] = plant, f
            frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def column_label(plant: str, gains: str, f: str) -> str:
    return f"{plant}<br>{GAINS[gains]}<br>{F_CASES[f][0]}"


_MARK = {"yes": "yes", "no": "**no**", "not evaluated": "n.e."}


def matrix(df: pd.DataFrame) -> pd.DataFrame:
    """Claims (rows, in :data:`benchmarks.sweep.claims.CLAIMS` order) x plant x gains x f
    (columns): ``yes`` / ``**no**`` / ``n.e.`` (not evaluated) / blank (not run)."""
    from benchmarks.sweep.claims import CLAIMS

    cols = [(p, g, f) for p in PLANTS for g in GAINS for f in F_CASES]
    out = pd.DataFrame({"claim": [f"`{c.id}`" for c in CLAIMS]})
    for p, g, f in cols:
        sel = df[(df["plant"] == p) & (df["gains"] == g) & (df["f"] == f)] if len(df) else df
        holds = dict(zip(sel.get("id", []), sel.get("holds", []), strict=True))
        out[column_label(p, g, f)] = [_MARK.get(holds.get(c.id, ""), "") for c in CLAIMS]
    return out


def _runs(root: Path) -> pd.DataFrame:
    """Every cell's table2.csv rows of our runs (plant, f, gains, law, status, errors)."""
    frames = []
    for plant in PLANTS:
        for f in F_CASES:
            p = root / plant / f / "table2.csv"
            if not p.is_file():
                continue
            t = pd.read_csv(p)
            t = t[t["source"] == "vmsctl"].copy()
            gs = t.get("controller.gain_set", pd.Series([""] * len(t), index=t.index))
            t["gains"] = ["tuned" if g == "tuned" else "plant" for g in gs.astype(str)]
            t["plant"], t["f"] = plant, F_CASES[f][0]
            frames.append(t[["plant", "f", "gains", "controller", "status", "pos_mean_cm",
                             "ori_mean", "energy_thrusters", "energy_joints", "warnings"]])
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def _md(df: pd.DataFrame) -> str:
    from tabulate import tabulate

    return tabulate(df.fillna("").astype(str), headers="keys", tablefmt="github",
                    showindex=False, disable_numparse=True)


def _git_commit() -> str:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                           capture_output=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, text=True, capture_output=True, timeout=10).stdout
        return r.stdout.strip() + (" (uncommitted changes)" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def refresh_claims(root: Path) -> None:
    """Re-evaluate claims.{csv,md} of every cell under ``root`` with the current
    :data:`benchmarks.sweep.claims.CLAIMS` (a cell's sweep may predate a change of the rules)."""
    from benchmarks.sweep.claims import write_claims

    for plant in PLANTS:
        for f in F_CASES:
            d = root / plant / f
            if d.is_dir() and any(d.glob("*/.hydra/config.yaml")):
                write_claims(d)


def write_page(root: Path, page: Path, command: str, log: list[dict] | None = None,
               refresh: bool = True) -> str:
    """The results page (module docstring) from the cells under ``root`` (their claims
    re-evaluated first unless ``refresh`` is false); its text."""
    if refresh:
        refresh_claims(root)
    df = load_cells(root)
    if df.empty:
        raise FileNotFoundError(f"{root}: no <plant>/<f>/claims.csv below it "
                                "(run python -m benchmarks.cross_plant first)")
    parts = ["# Results: the paper's claims on every plant", "",
             f"Generated by `{command}` at commit {_git_commit()}, "
             f"{_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC, from `{root}`. Each column is "
             "one Table 2 sweep (`experiment=cross_plant`: the four laws of Table 1 under the "
             "paper's 40 % model error) on the plant's own scenario; a claim holds (`yes`), "
             "fails (`**no**`) or is not evaluated (`n.e.`: a run failed or a law is "
             "missing). Claims, thresholds and rules: [claims.md](claims.md). A claim that "
             "fails on a plant is a finding; the plants, scenarios and thresholds were not "
             "tuned to make any hold.", "", "## The claims matrix", ""]
    full = matrix(df)
    for plant in PLANTS:  # one table per plant: claims x (gains, f)
        cols = [c for c in full.columns if c.startswith(f"{plant}<br>")]
        part = full[["claim", *cols]].rename(columns={c: c.split("<br>", 1)[1] for c in cols})
        parts += [f"### {plant}", "", _md(part), ""]
    if log:
        total = sum(e["wall_s"] for e in log)
        each = ", ".join(f"{e['plant']}/{e['f']} {e['wall_s']:.0f} s" for e in log)
        parts += [f"Wall time: {total:.0f} s for {len(log)} multiruns ({each}); exit codes: "
                  + ", ".join(str(e["rc"]) for e in log) + ".", ""]
    bad = df[df["holds"] != "yes"]
    parts += ["## Why the claims that fail fail", "",
              "The numbers are ratios law_a / law_b of the metric; the cause is what the "
              "runs' diagnostics recorded (saturated fraction, sliding-condition margin, "
              "active-set switches, status, other warnings).", ""]
    for r in bad.itertuples():
        parts.append(f"- **{r.plant}, {GAINS[r.gains]}, {F_CASES[r.f][0]}**, `{r.id}` "
                     f"({r.holds}): {r.numbers or '-'}. Cause: {r.cause or '-'}")
    runs = _runs(root)
    for c in ("pos_mean_cm", "ori_mean", "energy_thrusters", "energy_joints"):
        if c in runs:
            runs[c] = [f"{v:.4g}" for v in runs[c]]
    if len(runs):
        parts += ["", "## Every run", "", "Steady-state mean end-effector position error "
                  "(cm) and orientation error, energy proxies, warnings.", "", _md(runs)]
    text = "\n".join(parts) + "\n"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)
    return text


def _read_log(root: Path, command: str) -> tuple[str, list[dict] | None]:
    """The command and the per-multirun log a run of the matrix left in ``root`` (its
    ``cross_plant_command.txt`` and ``cross_plant_runs.csv``), else ``command`` and None."""
    cmd = root / "cross_plant_command.txt"
    runs = root / "cross_plant_runs.csv"
    log = pd.read_csv(runs).to_dict("records") if runs.is_file() else None
    return (cmd.read_text().strip() if cmd.is_file() else command), log


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(prog="python -m benchmarks.cross_plant",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--short", action="store_true", help="the _short scenarios (CI, ~minutes)")
    p.add_argument("--dir", default=None, help="output root (default multirun/cross_plant"
                   "[_short]/<date>)")
    p.add_argument("--page", default=str(ROOT / "docs" / "results.md"), help="results page")
    p.add_argument("--page-only", action="store_true", help="write the page from --dir only")
    a = p.parse_args(argv)
    stamp = f"{_dt.datetime.now():%Y-%m-%d_%H-%M-%S}"
    root = Path(a.dir or ROOT / "multirun" / f"cross_plant{'_short' * a.short}" / stamp)
    command = " ".join(["python -m benchmarks.cross_plant", *(["--short"] * a.short),
                        *(["--", *extra] if extra else [])])
    if a.page_only:
        if not root.is_dir():
            print(f"vmsctl: error: --dir {root}: no such directory", file=sys.stderr)
            return 2
        command, log = _read_log(root, command)
    else:
        root.mkdir(parents=True, exist_ok=True)
        log = run_matrix(root, a.short, extra)
        pd.DataFrame(log).to_csv(root / "cross_plant_runs.csv", index=False)
        (root / "cross_plant_command.txt").write_text(command + "\n")
    try:
        write_page(root, Path(a.page), command, log)
    except FileNotFoundError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {a.page} (from {root})")
    return 0 if not log or all(e["rc"] == 0 for e in log) else 1


if __name__ == "__main__":
    sys.exit(main())
