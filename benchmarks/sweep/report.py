"""One HTML page per sweep or study: ``python -m benchmarks.report DIR`` -> ``DIR/report.html``.

DIR is a sweep dir of ``benchmarks.run -m`` (``experiment=table2``, ``baselines``,
``robustness``, ``montecarlo`` or any other sweep), a study dir of ``benchmarks.tune.study``
(``tune.dir``), or a single run's output dir. The report is written at the end of every sweep
(:class:`ReportCallback`, ``conf/config.yaml``: after every other multirun-end callback, so the
tables, figures and claims of the sweep are in it), at the end of every tuning study and after
``benchmarks.viz.render`` (the video beside it); this command writes it again from the files.

The page (:mod:`benchmarks.sweep.report_html`) is one self-contained file, opened from disk with no
network: no CDN, inline style and a small vanilla script (sortable tables, a page check). It
holds, where the dir has them:

- the study's table(s), sortable: ``table2.csv`` (the paper's rows in grey), ``baselines.csv``,
  ``robustness.csv`` and ``margins.csv``, ``montecarlo.csv`` and ``montecarlo_runs.csv``,
  ``trials.csv`` and ``best.yaml`` of a tuning study;
- the claims (``claims.csv``, else ``claims.md``: id, statement, plant, numbers, holds, cause);
- the statistics over seeds (``stats.csv``, drawn as intervals, and ``pairwise.csv``);
- the warnings of every job (its ``metrics.json``'s ``warnings``);
- every figure of the dir (``fig1``, ``fig2``, ``energy``, ``error_energy``, ``heatmap``,
  ``montecarlo``, ``objective``, ``pareto``, then any other PNG/SVG) embedded, with a link
  to its PDF where there is one;
- a rendered video (``video.mp4``/``.gif``/``.webp``) beside it, linked relatively;
- the jobs: number, law, status, overrides, links (relative) to each job's files;
- provenance: git commit(s) and whether dirty, code hash, versions, timestamps, host, the
  command that reproduces the dir and the one that rewrites this page.

A DIR that does not exist, or holds none of these (no job dir, no known result file), is one
line ``vmsctl: error: ...`` and exit 2.
"""

from __future__ import annotations

import argparse
import csv
import os
import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from benchmarks.sweep import report_html as H

__all__ = ["write_report", "collect", "Report", "ReportCallback", "ReportError", "kind_of",
           "reproduce_command", "TABLE_FILES", "FIGURE_ORDER", "main"]

#: result tables in the order shown: file -> caption
TABLE_FILES = {
    "table2.csv": "Table 2: steady-state end-effector pose errors (position cm, std mm; "
                  "orientation: vector part of the error quaternion) and energy proxies; "
                  "grey rows: Dyrhaug et al. (2023), Table 2",
    "baselines.csv": "The laws beside the baselines: Table 2's metrics, per-task RMS, input "
                     "total variation, time in saturation, energy, evaluation time",
    "robustness.csv": "Robustness grid: per law and cell of model error x disturbance",
    "margins.csv": "Robustness margins per law",
    "montecarlo.csv": "Monte Carlo summary per law over its seeds",
    "montecarlo_runs.csv": "Monte Carlo: every run",
    "trials.csv": "Tuning study: every trial",
}
#: figures shown first, in this order (stems); any other PNG/SVG of the dir follows
FIGURE_ORDER = ("fig1", "fig2", "energy", "error_energy", "heatmap", "montecarlo", "objective",
                "pareto")
_VIDEO_NAMES = ("video.mp4", "video.webp", "video.gif")
_JOB_FILES = ("metrics.json", "timeseries.csv.gz", "frames.npz", "video.mp4", "video.webp",
              "video.gif", ".hydra/config.yaml", ".hydra/overrides.yaml")
_MAX_ROWS = 5000


class ReportError(FileNotFoundError):
    """DIR is missing or no sweep, study or run dir."""


@dataclass
class Report:
    """What a report shows, read from its dir (:func:`collect`)."""

    root: Path
    kind: str  # tune | robustness | montecarlo | baselines | table2 | sweep | run
    tables: list[tuple[str, str, list[str], list[list[str]]]] = field(default_factory=list)
    claims: tuple[list[str], list[list[str]]] | None = None
    claims_md: str | None = None
    stats: tuple[list[str], list[list[str]]] | None = None
    pairwise: tuple[list[str], list[list[str]]] | None = None
    jobs: list = field(default_factory=list)  # benchmarks.sweep.aggregate.Job
    figures: list[Path] = field(default_factory=list)
    videos: list[Path] = field(default_factory=list)
    best_yaml: str | None = None
    provenance: dict[str, Any] = field(default_factory=dict)


# ---------------------------------------------------------------------------- reading
def _csv(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return (rows[0], rows[1:_MAX_ROWS + 1]) if rows else ([], [])


def kind_of(root: Path) -> str | None:
    """The kind of dir ``root`` is, from its files; None for a foreign dir."""
    has = lambda name: (root / name).exists()  # noqa: E731
    if has("trials.csv") or has("best.yaml") or has("study.journal"):
        return "tune"
    for kind in ("robustness", "montecarlo", "baselines", "table2"):
        if has(f"{kind}.csv"):
            return kind
    if has("metrics.json"):
        return "run"
    if any(root.glob("*/.hydra/config.yaml")) or any(root.glob("*/*/.hydra/config.yaml")):
        return "sweep"
    return None


def _figures(root: Path) -> list[Path]:
    found = sorted(p for p in root.iterdir() if p.suffix.lower() in (".png", ".svg")
                   and p.is_file() and not p.name.startswith("."))
    first = [p for stem in FIGURE_ORDER for p in found if p.stem == stem]
    return first + [p for p in found if p not in first]


def _jobs(root: Path, kind: str) -> list:
    if kind == "tune":
        return []
    from benchmarks.sweep.jobs import load_jobs

    return load_jobs(root)


def collect(directory: str | Path) -> Report:
    """Read everything the report of ``directory`` shows; ReportError for a foreign dir."""
    root = Path(directory)
    if not root.is_dir():
        raise ReportError(f"DIR={root} is invalid: expected an existing sweep, study or run dir "
                          "(no such directory)")
    kind = kind_of(root)
    if kind is None:
        raise ReportError(f"DIR={root} is invalid: expected a sweep dir (job dirs with "
                          ".hydra/config.yaml), a run dir (metrics.json) or a tuning study dir "
                          "(trials.csv, best.yaml); it holds none of them")
    rep = Report(root, kind)
    main = "trials.csv" if kind == "tune" else f"{kind}.csv"  # the study's own table first
    for name in sorted(TABLE_FILES, key=lambda n: n != main):
        if (root / name).is_file():
            rep.tables.append((name, TABLE_FILES[name], *_csv(root / name)))
    if (root / "claims.csv").is_file():
        rep.claims = _csv(root / "claims.csv")
    elif (root / "claims.md").is_file():
        rep.claims_md = (root / "claims.md").read_text(encoding="utf-8")
    for name in ("stats", "pairwise"):
        if (root / f"{name}.csv").is_file():
            setattr(rep, name, _csv(root / f"{name}.csv"))
    if (root / "best.yaml").is_file():
        rep.best_yaml = (root / "best.yaml").read_text(encoding="utf-8")
    rep.jobs = _jobs(root, kind)
    rep.figures = _figures(root)
    rep.videos = [root / v for v in _VIDEO_NAMES if (root / v).is_file()]
    rep.provenance = _provenance(rep)
    return rep


# ---------------------------------------------------------------------------- provenance
def _hydra_overrides(root: Path, kind: str) -> tuple[list[str], list[str]] | None:
    """(task overrides, hydra overrides) of the sweep (``multirun.yaml``) or run
    (``.hydra/hydra.yaml``) in ``root``."""
    f = root / ("multirun.yaml" if kind != "run" else ".hydra/hydra.yaml")
    if not f.is_file():
        return None
    cfg = OmegaConf.load(f)
    task = OmegaConf.select(cfg, "hydra.overrides.task", default=[]) or []
    hyd = OmegaConf.select(cfg, "hydra.overrides.hydra", default=[]) or []
    return [str(t) for t in task], [str(t) for t in hyd]


def _quoted(tokens: list[str]) -> str:
    return " ".join(shlex.quote(t) for t in tokens)


def reproduce_command(root: Path, kind: str, best: dict | None = None) -> str | None:
    """The command that makes ``root`` again (Hydra's recorded overrides; a tuning study's
    from its best.yaml), with the output dir set to ``root``."""
    if kind == "tune":
        if not best:
            return None
        study = best.get("study") or {}
        extra = [f"tune.dir={root}"] + [f"tune.{k}={study[k]}" for k in ("n_trials", "n_jobs",
                                                                         "seed") if k in study]
        return "python -m benchmarks.tune " + _quoted(list(best.get("overrides") or []) + extra)
    ov = _hydra_overrides(root, kind)
    if ov is None:
        return None
    task, hyd = ov
    key = "hydra.run.dir" if kind == "run" else "hydra.sweep.dir"
    # -m says hydra.mode=MULTIRUN (Hydra records it among the hydra overrides)
    hyd = [h for h in hyd if not h.startswith((key + "=", "hydra.mode="))] + [f"{key}={root}"]
    mode = [] if kind == "run" else ["-m"]
    return "python -m benchmarks.run " + _quoted(mode + task + hyd)


def _provenance(rep: Report) -> dict[str, Any]:
    provs = [j.metrics.get("provenance") or {} for j in rep.jobs]
    provs = [p for p in provs if p]
    best = None
    if rep.best_yaml is not None:
        import yaml

        try:
            best = yaml.safe_load(rep.best_yaml)
        except yaml.YAMLError:
            best = None
    if best and not provs:
        bp = best.get("provenance") or {}
        provs = [{"git": {"commit": bp.get("commit"), "dirty": bp.get("dirty")},
                  "versions": bp.get("versions") or {}}]
    commits = sorted({f"{(p.get('git') or {}).get('commit')}"
                      f"{' (dirty)' if (p.get('git') or {}).get('dirty') else ''}"
                      for p in provs if (p.get("git") or {}).get("commit")})
    stamps = sorted(p["timestamp"] for p in provs if p.get("timestamp"))
    versions = provs[0].get("versions") if provs else None
    return {
        "commits": commits,
        "code_sha256": sorted({p["code_sha256"] for p in provs if p.get("code_sha256")}),
        "versions": versions or {},
        "timestamps": (stamps[0], stamps[-1]) if stamps else None,
        "hosts": sorted({(p.get("platform") or {}).get("node") for p in provs
                         if (p.get("platform") or {}).get("node")}),
        "command": reproduce_command(rep.root, rep.kind, best),
        "regenerate": f"python -m benchmarks.report {shlex.quote(str(rep.root))}",
    }


# ---------------------------------------------------------------------------- sections
def _rel(rep: Report, path: Path) -> str:
    return Path(os.path.relpath(path, rep.root)).as_posix()


def _table_section(name: str, caption: str, header: list[str], rows: list[list[str]]) -> str:
    tid = "t-" + name.replace(".", "-")
    src = header.index("source") if "source" in header else None
    row_class = (lambda r: "paper" if src is not None and r[src] == "paper" else "")
    note = f" (first {_MAX_ROWS} rows)" if len(rows) >= _MAX_ROWS else ""
    return (f"<h3>{H.esc(name)}</h3><p class=\"sub\">{H.esc(caption)}; {len(rows)} rows{note}; "
            f"{H.link(name)}</p>" + H.table(header, rows, tid, row_class=row_class))


_CLAIM_FIRST = ("id", "holds", "plant", "statement", "numbers", "cause")


def _claims_section(rep: Report) -> str:
    if rep.claims is not None:
        header, rows = rep.claims
        order = [c for c in _CLAIM_FIRST if c in header] + [c for c in header
                                                             if c not in _CLAIM_FIRST]
        idx = [header.index(c) for c in order]
        shown = []
        for r in rows:
            cells = [H.esc(r[i]) if i < len(r) else "" for i in idx]
            if "holds" in order:
                k = order.index("holds")
                val = cells[k].strip().lower()
                cls = "yes" if val in ("true", "1", "yes") else (
                    "no" if val in ("false", "0", "no") else "")
                cells[k] = f'<span class="{cls}">{cells[k]}</span>'
            shown.append(cells)
        return H.table(order, shown, "t-claims", raw_columns=order, wrap=True) + \
            f"<p class=\"sub\">{H.link('claims.csv')}</p>"
    if rep.claims_md is not None:
        return f"<pre>{H.esc(rep.claims_md)}</pre><p class=\"sub\">{H.link('claims.md')}</p>"
    return ""


def _stats_section(rep: Report) -> str:
    out = []
    if rep.stats is not None:
        header, rows = rep.stats
        dicts = [dict(zip(header, r, strict=False)) for r in rows]
        metrics = list(dict.fromkeys(d.get("metric", "") for d in dicts))
        svgs = [H.intervals_svg(f"{m}: mean (dot), median (tick), interval (bar)",
                                [d for d in dicts if d.get("metric", "") == m]) for m in metrics]
        out.append(f'<div class="figs">{"".join(svgs)}</div>')
        out.append("<h3>stats.csv</h3>" + H.table(header, rows, "t-stats"))
    if rep.pairwise is not None:
        header, rows = rep.pairwise
        out.append("<h3>pairwise.csv</h3><p class=\"sub\">paired by seed; p_holm: Holm's "
                   "correction over the comparisons</p>" + H.table(header, rows, "t-pairwise"))
    return "".join(out)


def _warnings_section(rep: Report) -> str:
    items = []
    for j in rep.jobs:
        ws = j.metrics.get("warnings") or []
        if ws:
            lis = "".join(f"<li>{H.esc(w)}</li>" for w in ws)
            items.append(f"<h3>{H.esc(j.controller)}, job {H.link(_rel(rep, j.dir) + '/')}"
                         f"</h3><ul class=\"warn\">{lis}</ul>")
    if not items:
        return f"<p>None of the {len(rep.jobs)} jobs recorded a warning.</p>"
    return "".join(items)


def _figures_section(rep: Report) -> str:
    figs = []
    for p in rep.figures:
        pdf = p.with_suffix(".pdf")
        links = [(_rel(rep, pdf), "PDF")] if pdf.is_file() else []
        figs.append(H.figure(p, p.name, links))
    return f'<div class="figs">{"".join(figs)}</div>'


def _video_section(rep: Report) -> str:
    vids = [H.video(_rel(rep, v), f"{v.name}: rendered by benchmarks.render") for v in rep.videos]
    return f'<div class="figs">{"".join(vids)}</div>'


def _jobs_section(rep: Report) -> str:
    header = ["job", "law", "status", "warnings", "wall_s", "files", "overrides"]
    rows = []
    for j in rep.jobs:
        rel = _rel(rep, j.dir)
        files = " ".join(H.link(f"{rel}/{f}", f) for f in _JOB_FILES if (j.dir / f).is_file())
        ov = " ".join(f"{k}={v}" for k, v in j.overrides.items())
        rows.append([H.link(rel + "/", rel), H.esc(j.controller),
                     f'<span class="st-{H.esc(j.metrics.get("status"))}">'
                     f'{H.esc(j.metrics.get("status"))}</span>',
                     str(len(j.metrics.get("warnings") or [])),
                     H.esc(H.number_text(str(j.metrics.get("wall_time", "")))[0]), files,
                     H.esc(ov)])
    return H.table(header, rows, "t-jobs", raw_columns=header)


def _provenance_section(rep: Report) -> str:
    p = rep.provenance
    items = [("kind", rep.kind), ("directory", str(rep.root.resolve())),
             ("git commit", ", ".join(p["commits"]) or "unknown (not a git checkout)"),
             ("code sha256", ", ".join(c[:16] for c in p["code_sha256"]) or "unknown")]
    if p["timestamps"]:
        items.append(("run", " to ".join(dict.fromkeys(p["timestamps"]))))
    if p["hosts"]:
        items.append(("host", ", ".join(p["hosts"])))
    items += [(k, str(v)) for k, v in (p["versions"] or {}).items()]
    cmd = p["command"] or "not recorded (no multirun.yaml / .hydra/hydra.yaml / best.yaml)"
    return (H.definition_list(items) + "<h3>Reproduce</h3><pre>" + H.esc(cmd) + "</pre>"
            "<h3>This page again</h3><pre>" + H.esc(p["regenerate"]) + "</pre>")


_TITLES = {"table2": "Table 2 sweep", "baselines": "Baselines sweep",
           "robustness": "Robustness study", "montecarlo": "Monte Carlo study",
           "tune": "Tuning study", "sweep": "Sweep", "run": "Run"}


def render(rep: Report) -> str:
    """The HTML of ``rep``."""
    sections: list[tuple[str, str, str]] = []
    if rep.tables:
        sections.append(("tables", "Results", "".join(_table_section(*t) for t in rep.tables)))
    if rep.claims is not None or rep.claims_md is not None:
        sections.append(("claims", "Claims", _claims_section(rep)))
    if rep.stats is not None or rep.pairwise is not None:
        sections.append(("stats", "Statistics over seeds", _stats_section(rep)))
    if rep.best_yaml is not None:
        sections.append(("best", "Best gains (best.yaml)", f"<pre>{H.esc(rep.best_yaml)}</pre>"))
    if rep.figures:
        sections.append(("figures", "Figures", _figures_section(rep)))
    if rep.videos:
        sections.append(("video", "Video", _video_section(rep)))
    if rep.jobs:
        sections.append(("warnings", "Warnings", _warnings_section(rep)))
        sections.append(("jobs", "Jobs", _jobs_section(rep)))
    sections.append(("provenance", "Provenance", _provenance_section(rep)))
    n_ok = sum(1 for j in rep.jobs if j.metrics.get("status") == "ok")
    sub = (f"{H.esc(str(rep.root))} &middot; {len(rep.jobs)} jobs, {n_ok} ok"
           if rep.jobs else H.esc(str(rep.root)))
    footer = (f"<p>Written by benchmarks.report (vmsctl); rewrite it with "
              f"<code>{H.esc(rep.provenance['regenerate'])}</code>.</p>")
    return H.page(f"vmsctl: {_TITLES.get(rep.kind, rep.kind)} {rep.root.name}", sub, sections,
                  footer)


def write_report(directory: str | Path, quiet: bool = True) -> Path:
    """Write ``directory/report.html`` (atomically); returns its path."""
    from vmsctl.jobs.jobfiles import write_atomic

    rep = collect(directory)
    out = rep.root / "report.html"
    write_atomic(out, render(rep).encode("utf-8"))
    if not quiet:
        print(f"wrote {out}", flush=True)
    return out


def write_report_quietly(directory: str | Path, after: str, quiet: bool = False) -> Path | None:
    """:func:`write_report` at the end of ``after`` (a sweep, a study, a render): a report
    that cannot be written is one line on stderr, never a failure of what it reports on."""
    try:
        return write_report(directory, quiet=quiet)
    except Exception as exc:  # noqa: BLE001 - the results themselves are written
        print(f"vmsctl: warning: report.html of {directory} not written after {after} "
              f"({type(exc).__name__}: {exc}); rerun: python -m benchmarks.report {directory}",
              file=sys.stderr, flush=True)
        return None


class ReportCallback(Callback):
    """Writes ``report.html`` into the sweep dir at the end of a multirun (``conf/config.yaml``:
    ``hydra.callbacks.report``, listed first so that it runs last)."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        write_report_quietly(Path(config.hydra.sweep.dir), "the sweep")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.report",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("dir", help="a sweep dir, a tuning study dir (tune.dir) or a run dir")
    a = p.parse_args(argv)
    try:
        write_report(a.dir, quiet=False)
    except ReportError as exc:
        print(f"vmsctl: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

