"""How long a study's end takes over many runs: ``python -m benchmarks.perf.aggregate SWEEP``.

Issue 28 (item 5): a 1000-run Monte Carlo study must aggregate in at most 10 s. Running 1000
jobs to measure that is hours here, so this synthesises the study: ``--runs`` job dirs in a
temporary dir (``--out`` to keep them), each a copy of the files of one job of ``SWEEP`` (a
finished sweep, e.g. a few short ``experiment=montecarlo`` runs), job k taking job
``k % n`` of SWEEP with its seed changed to ``k // n`` (the seed in ``metrics.json``'s
provenance config, its seed keys, ``.hydra/config.yaml``, ``.hydra/overrides.yaml``) and its
job number to k (``.hydra/hydra.yaml``). Then it times the study's end as the sweep's
multirun-end callbacks run it: :class:`benchmarks.sweep.aggregate.AggregateCallback` with ``kind``
(tables, statistics, claims and, unless ``--no-figures``, the figures), then
:class:`benchmarks.sweep.report.ReportCallback` (``report.html``), and prints one JSON line:
``{"runs", "kind", "figures", "aggregate_s", "report_s", "end_s"}``. ``--profile`` writes a
pyinstrument profile (the ``perf`` extra) beside it as ``aggregate_profile.txt``.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["synthesise", "time_aggregate", "main"]

_SEED_KEYS = ("model_error", "sensing", "disturbance")


def _job_dirs(sweep: Path) -> list[Path]:
    dirs = [p.parent for p in sweep.glob("*/metrics.json")]
    return sorted(dirs, key=lambda p: (not p.name.isdigit(), int(p.name) if p.name.isdigit()
                                       else 0, p.name))


def _reseed_metrics(text: str, seed: int, num: int, out_dir: Path) -> str:
    m = json.loads(text)
    cfg = (m.get("provenance") or {}).get("config") or {}
    old = cfg.get("seed")
    cfg["seed"] = seed
    for k in _SEED_KEYS:
        if isinstance(cfg.get(k), dict) and cfg[k].get("seed") == old:
            cfg[k]["seed"] = seed
    m["provenance"]["seed"] = seed
    m["overrides"] = [f"seed={seed}" if o.startswith("seed=") else o
                      for o in m.get("overrides") or []]
    m["output_dir"] = str(out_dir)
    return json.dumps(m)


def synthesise(sweep: str | Path, out: str | Path, runs: int) -> Path:
    """``runs`` job dirs under ``out`` made from the job dirs of ``sweep`` (module docstring)."""
    src = _job_dirs(Path(sweep))
    if not src:
        raise FileNotFoundError(f"{sweep}: no finished job dirs (*/metrics.json)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for k in range(runs):
        s, seed = src[k % len(src)], k // len(src)
        d = out / str(k)
        shutil.copytree(s, d, dirs_exist_ok=True)
        mf = d / "metrics.json"
        mf.write_text(_reseed_metrics(mf.read_text(), seed, k, d))
        ov = d / ".hydra" / "overrides.yaml"
        ov.write_text(re.sub(r"^- seed=.*$", f"- seed={seed}", ov.read_text(), flags=re.M))
        cf = d / ".hydra" / "config.yaml"
        cf.write_text(re.sub(r"^(\s*)seed: .*$", rf"\g<1>seed: {seed}", cf.read_text(),
                             flags=re.M))
        hf = d / ".hydra" / "hydra.yaml"
        text = re.sub(r"^(    num: )\d+$", rf"\g<1>{k}", hf.read_text(), flags=re.M)
        hf.write_text(re.sub(r"^(    id: ).*$", rf"\g<1>{k}", text, flags=re.M))
    for f in ("multirun.yaml",):
        if (Path(sweep) / f).is_file():
            shutil.copy(Path(sweep) / f, out / f)
    return out


def time_aggregate(sweep: Path, kind: str, figures: bool, profile: Path | None = None
                   ) -> tuple[float, float]:
    """Seconds the study's end takes on ``sweep``: the aggregation, the report."""
    from omegaconf import OmegaConf

    from benchmarks.sweep.aggregate import AggregateCallback
    from benchmarks.sweep.report import ReportCallback

    cb = AggregateCallback(figures=figures, kind=kind)
    config = OmegaConf.create({"hydra": {"sweep": {"dir": str(sweep)}}})
    prof = None
    if profile is not None:
        from pyinstrument import Profiler

        prof = Profiler()
        prof.start()
    t0 = time.perf_counter()
    cb.on_multirun_end(config)  # the tables, statistics, claims, figures, exit status
    t1 = time.perf_counter()
    ReportCallback().on_multirun_end(config)
    t2 = time.perf_counter()
    if prof is not None:
        prof.stop()
        profile.write_text(prof.output_text(unicode=False, color=False))
    return t1 - t0, t2 - t1


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.perf.aggregate",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("sweep", help="a finished sweep dir whose job dirs are copied")
    p.add_argument("--runs", type=int, default=1000)
    p.add_argument("--kind", default="montecarlo", help="montecarlo | robustness | table2")
    p.add_argument("--out", help="where the synthesised study goes (default: a temp dir, "
                   "removed after)")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--profile", action="store_true", help="pyinstrument profile of the end")
    a = p.parse_args(argv)
    tmp = None if a.out else tempfile.mkdtemp(prefix="vmsctl-agg-")
    out = Path(a.out or tmp)
    try:
        synthesise(a.sweep, out, a.runs)
        prof = out / "aggregate_profile.txt" if a.profile else None
        agg, rep = time_aggregate(out, a.kind, not a.no_figures, prof)
        print(json.dumps({"runs": a.runs, "kind": a.kind, "figures": not a.no_figures,
                          "aggregate_s": round(agg, 3), "report_s": round(rep, 3),
                          "end_s": round(agg + rep, 3)}))
        if prof is not None:
            print(f"profile: {prof}", file=sys.stderr)
    finally:
        if tmp is not None and not a.profile:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
