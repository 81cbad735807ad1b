"""Re-make every shipped tuned set at one clean commit: ``python -m benchmarks.tune_shipped``.

The shipped sets are one :mod:`benchmarks.tune.study` study per plant and law
(:data:`PLANT_SCENARIOS` x the laws with a space in ``conf/tune/``), each on the plant's own
20 s scenario with :data:`STUDY_OVERRIDES` (30 trials, seed 0) and the tuner's defaults: the
fairness rule and trials asked in fixed batches, so the trials do not depend on
``tune.n_jobs``. This command

1. refuses a checkout that is not clean (tracked files changed or untracked files: a set
   must come from a commit; ``--allow-dirty`` runs anyway, with a warning, and best.yaml
   records ``dirty``);
2. runs the studies one after the other, each in its own process, in
   ``studies/shipped-<commit>/<plant>-<law>/`` (the same command again resumes them: the
   commit, and so every study's code identity, is the same);
3. when all ended with exit 0, installs them: ``best.yaml``, ``trials.csv``, the plots and the
   Optuna journal (where at most :data:`JOURNAL_MAX_BYTES`) into
   ``benchmarks/tuned/<plant>-<law>/``, and each best gain set as ``tuned_<plant>`` into
   ``conf/controller/<law>.yaml`` (:func:`write_gain_set`), to be committed.

``--plants aiauv,uvms`` / ``--laws csma,smc`` select a subset, ``--dry-run`` prints the
commands, ``--no-install`` only runs the studies; ``tune.*`` overrides (e.g.
``tune.n_jobs=2``) go to every study. Bad input is one line and exit 2.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import time
from pathlib import Path

import yaml

import benchmarks
from benchmarks.tune import study as tune
from vmsctl import provenance

__all__ = ["PLANT_SCENARIOS", "STUDY_OVERRIDES", "JOURNAL_MAX_BYTES", "study_args",
           "write_gain_set", "gain_set_block", "main"]

#: each shipped plant and its own 20 s scenario (conf/scenario/)
PLANT_SCENARIOS = {"aiauv": "paper", "uvms": "uvms", "space": "space"}
#: what every shipped study runs with, besides the tuner's defaults
STUDY_OVERRIDES = ("tune.n_trials=30", "tune.seed=0")
#: a journal larger than this is left in the staging dir (not shipped)
JOURNAL_MAX_BYTES = 2_000_000
SHIPPED_DIR = benchmarks.CONF_DIR.parent / "benchmarks" / "tuned"
CONTROLLER_DIR = benchmarks.CONF_DIR / "controller"
_COPIED = ("best.yaml", "trials.csv", "objective.png", "pareto.png")


def shipped_laws() -> list[str]:
    """The laws with a search space (``conf/tune/<law>.yaml``)."""
    return sorted(p.stem for p in tune.TUNE_CONF_DIR.glob("*.yaml"))


def study_args(plant: str, law: str, out: Path, extra: list[str]) -> list[str]:
    """The ``benchmarks.tune.study`` arguments of the shipped study of ``law`` on ``plant``."""
    plant_over = [] if plant == "aiauv" else [f"plant={plant}"]
    return [f"controller={law}", *plant_over, f"scenario={PLANT_SCENARIOS[plant]}",
            *STUDY_OVERRIDES, f"tune.dir={out}", *extra]


def _fmt(v) -> str:
    """A gain (or nested list of them) as YAML flow text, 4 significant digits as tuned."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{float(v):.4g}"


def gain_set_block(plant: str, law: str, best: dict) -> list[str]:
    """The ``tuned_<plant>`` entry of ``conf/controller/<law>.yaml`` for ``best`` (a
    best.yaml), with its provenance as comments."""
    prov = best.get("provenance") or {}
    feas = "feasible" if best["feasible"] else "INFEASIBLE (the least infeasible trial)"
    searched = ", ".join(f"{k}={v:.4g}" for k, v in (best.get("searched") or {}).items())
    paper = best["paper_gains"]
    lines = [f"  tuned_{plant}:  # benchmarks.tune_shipped at {str(prov.get('commit'))[:12]}"
             f" (dirty: {prov.get('dirty')}): {plant}, scenario={best['scenario']['name']}, "
             f"{best['study']['n_trials']} trials, seed {best['study']['seed']}, "
             f"{best['budgets'].get('rule', 'override')} rule: {feas}",
             f"    # (error {best['objective']['error']:.3g} vs the {paper['gain_set']} gains' "
             f"{paper['error']:.3g}; (12) {best['reference']['gain_set']} = 1); trial "
             f"{best['trial']}: {searched}",
             f"    # provenance: benchmarks/tuned/{plant}-{law}/best.yaml"]
    lines += [f"    {g}: {_fmt(v)}" for g, v in best["gain_sets"]["tuned"].items()]
    return lines


def write_gain_set(path: Path, name: str, block: list[str]) -> None:
    """Replace the entry ``name`` of the ``gain_sets`` mapping of the controller config
    ``path`` (its key line and the more indented lines under it) by ``block``, or add it at
    the end of the mapping; the rest of the file (comments included) is kept as it is."""
    lines = path.read_text().splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.startswith(f"  {name}:")), None)
    if start is None:
        top = lines.index("gain_sets:")
        start = end = next((i for i in range(top + 1, len(lines))
                            if lines[i] and not lines[i].startswith(" ")), len(lines))
    else:
        end = next((i for i in range(start + 1, len(lines))
                    if lines[i].strip() and not lines[i].startswith("    ")), len(lines))
    path.write_text("\n".join(lines[:start] + block + lines[end:]) + "\n")


def _install(stage: Path, plant: str, law: str) -> str:
    """Copy one finished study into benchmarks/tuned/ and its set into conf/controller/."""
    dest = SHIPPED_DIR / f"{plant}-{law}"
    dest.mkdir(parents=True, exist_ok=True)
    for name in _COPIED:
        shutil.copy2(stage / name, dest / name)
    journal = stage / "study.journal"
    kept = journal.stat().st_size <= JOURNAL_MAX_BYTES
    if kept:
        shutil.copy2(journal, dest / "study.journal")
    best = yaml.safe_load((stage / "best.yaml").read_text())
    write_gain_set(CONTROLLER_DIR / f"{law}.yaml", f"tuned_{plant}",
                   gain_set_block(plant, law, best))
    size = journal.stat().st_size / 1e3
    return (f"{dest} (journal {size:.0f} kB {'kept' if kept else 'left in ' + str(stage)}); "
            f"conf/controller/{law}.yaml tuned_{plant}")


def _not_of(stage: Path, commit: str, allow_dirty: bool) -> str:
    """Why the finished study in ``stage`` is not one of ``commit`` on a clean tree ("" if it
    is): its best.yaml records the commit and tree state the study process started from."""
    prov = yaml.safe_load((stage / "best.yaml").read_text()).get("provenance") or {}
    if prov.get("commit") != commit:
        return f"commit {str(prov.get('commit'))[:12]}"
    if not allow_dirty and (prov.get("dirty") or prov.get("untracked")):
        return "a tree that was not clean"
    return ""


def _parse(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.tune_shipped",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--plants", default=",".join(PLANT_SCENARIOS))
    ap.add_argument("--laws", default=",".join(shipped_laws()))
    ap.add_argument("--allow-dirty", action="store_true")
    ap.add_argument("--dry-run", action="store_true")
    ap.add_argument("--no-install", action="store_true")
    args, rest = ap.parse_known_args(argv)
    bad = [a for a in rest if not a.split("=", 1)[0].lstrip("+~").startswith("tune.")]
    if bad:
        raise ValueError(f"{bad[0]} is invalid: expected tune.* overrides (the shipped "
                         "experiments are fixed) or --plants/--laws/--allow-dirty/--dry-run/"
                         "--no-install")
    for key, have in (("--plants", PLANT_SCENARIOS), ("--laws", shipped_laws())):
        for v in getattr(args, key[2:]).split(","):
            if v not in have:
                raise ValueError(f"{key}={v} is invalid: expected a comma-separated subset of "
                                 f"{', '.join(have)}")
    return args, rest


def _clean_commit(allow_dirty: bool) -> str:
    """The commit to stamp the studies with; raises ValueError on a checkout that is not clean
    (unless ``allow_dirty``: then one loud warning line)."""
    git = provenance.git_info()
    if git is None:
        raise ValueError("the checkout is invalid: expected a git checkout (best.yaml records "
                         "its commit)")
    if git.get("dirty") or git.get("untracked"):
        what = (f"tracked files changed: {git.get('dirty')}, untracked files: "
                f"{git.get('untracked')}")
        if not allow_dirty:
            raise ValueError(f"the checkout at {git['commit'][:12]} is invalid: expected a "
                             f"clean tree ({what}); commit or stash, or pass --allow-dirty")
        print(f"[tune_shipped] WARNING: the checkout at {git['commit'][:12]} is NOT clean "
              f"({what}): every best.yaml records dirty; do not ship these sets",
              file=sys.stderr, flush=True)
    return git["commit"]


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args, extra = _parse(argv)
        commit = ((provenance.git_info() or {}).get("commit") or "unknown" if args.dry_run
                  else _clean_commit(args.allow_dirty))
    except ValueError as exc:
        print(f"vmsctl: error: ConfigError: {exc}", file=sys.stderr)
        return 2
    stage_root = Path("studies") / f"shipped-{commit[:12]}"
    pairs = [(p, law) for p in args.plants.split(",") for law in args.laws.split(",")]
    failed = []
    for i, (plant, law) in enumerate(pairs, 1):
        cmd = [sys.executable, "-m", "benchmarks.tune",
               *study_args(plant, law, stage_root / f"{plant}-{law}", extra)]
        print(f"[tune_shipped] {i}/{len(pairs)}: {' '.join(cmd[1:])}", flush=True)
        if args.dry_run:
            continue
        t0 = time.perf_counter()
        rc = subprocess.run(cmd, check=False).returncode
        print(f"[tune_shipped] {plant}-{law}: exit {rc}, {time.perf_counter() - t0:.0f} s",
              flush=True)
        if rc != 0:
            failed.append(f"{plant}-{law} (exit {rc})")
    if failed:
        print(f"vmsctl: error: {len(failed)} studies did not finish: {', '.join(failed)}; "
              "nothing installed (the same command resumes them)", file=sys.stderr)
        return 1
    if args.dry_run or args.no_install:
        return 0
    stale = [f"{plant}-{law} ({why})" for plant, law in pairs
             if (why := _not_of(stage_root / f"{plant}-{law}", commit, args.allow_dirty))]
    if stale:
        print(f"vmsctl: error: {len(stale)} studies are not of commit {commit[:12]}: "
              f"{', '.join(stale)}; nothing installed (the checkout changed during the "
              "re-make?)", file=sys.stderr)
        return 1
    for plant, law in pairs:
        print(f"[tune_shipped] installed {_install(stage_root / f'{plant}-{law}', plant, law)}",
              flush=True)
    print(f"[tune_shipped] {len(pairs)} sets from commit {commit[:12]}: commit benchmarks/tuned/"
          " and conf/controller/", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
