"""Promote a sweep's table to a committed baseline, on purpose.

    python -m benchmarks.run -m experiment=table2 hydra.sweep.dir=DIR
    python -m benchmarks.baseline DIR                    # -> benchmarks/baselines/table2.csv
    python -m benchmarks.run -m experiment=table2 scenario=short hydra.sweep.dir=DIR
    python -m benchmarks.baseline DIR --name table2_short

Writes ``benchmarks/baselines/<name>.csv`` (the sweep's ``table2.csv``, our rows and the paper's)
and ``<name>.meta.json`` beside it: the sweep's overrides, every job's resolved config and
config hash, and the provenance (vmsctl commit, MuJoCo / numpy / Python versions, platform)
of the runs that produced it. ``benchmarks.gate.regress`` gates new tables against it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

BASELINES = Path(__file__).resolve().parents[1] / "baselines"


def promote(sweep_dir: Path, name: str = "table2", out_dir: Path = BASELINES) -> Path:
    sweep_dir = Path(sweep_dir)
    table = sweep_dir / "table2.csv"
    if not table.is_file():
        raise FileNotFoundError(f"{table}: no table2.csv (run benchmarks.aggregate first)")
    jobs = []
    for mfile in sorted(sweep_dir.glob("*/metrics.json")):
        m = json.loads(mfile.read_text())
        prov = m.get("provenance", {})
        jobs.append({
            "job": mfile.parent.name,
            "controller": m.get("controller"),
            "status": m.get("status"),
            "overrides": m.get("overrides"),
            "config_hash": prov.get("config_hash") or prov.get("config_sha256"),
            "config": prov.get("config"),
        })
        last_prov = prov
    if not jobs:
        raise FileNotFoundError(f"{sweep_dir}: no job metrics.json found")
    versions = {k: v for k, v in last_prov.items()
                if k not in ("config", "config_hash", "config_sha256")}
    multirun = sweep_dir / "multirun.yaml"
    meta = {
        "name": name,
        "source_sweep_dir": str(sweep_dir),
        "regenerate": (f"python -m benchmarks.run -m experiment=table2"
                       f"{' scenario=short' if name.endswith('_short') else ''} "
                       f"hydra.sweep.dir=DIR && python -m benchmarks.baseline DIR --name {name}"),
        "provenance": versions,
        "jobs": jobs,
        "multirun_yaml": multirun.read_text() if multirun.is_file() else None,
    }
    out_dir.mkdir(parents=True, exist_ok=True)
    dst = out_dir / f"{name}.csv"
    shutil.copyfile(table, dst)
    (out_dir / f"{name}.meta.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    return dst


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("--name", default="table2", help="baseline name (table2 | table2_short)")
    ap.add_argument("--out-dir", type=Path, default=BASELINES)
    a = ap.parse_args(argv)
    try:
        dst = promote(a.sweep_dir, a.name, a.out_dir)
    except FileNotFoundError as exc:
        print(f"baseline: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {dst} and {dst.with_suffix('.meta.json').name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
