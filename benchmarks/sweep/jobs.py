"""Reading a sweep's jobs: each job dir's resolved config, overrides and metrics as a
:class:`Job` (:func:`load_jobs`, :func:`load_job`, through a :class:`FileCache`), the keys a
sweep varies (:func:`swept_keys`, :func:`experiment_keys`), the laws' order and equations, and
the paper's Table 2. The layer every study module reads jobs through (tables, figures,
robustness, claims, statistics, comparison).
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from vmsctl.jobs.jobfiles import write_atomic

LAW_ORDER = ("standard", "hydrodynamic", "smc", "csma")
EQUATIONS = {"standard": "(12)", "hydrodynamic": "(13)", "smc": "(14)", "csma": "(16)"}
METRIC_COLUMNS = ("pos_mean_cm", "pos_max_cm", "pos_std_mm", "ori_mean", "ori_max", "ori_std",
                  "energy_thrusters", "energy_joints", "pos_rate")
#: fixed columns; swept keys other than controller/model_error/disturbance go after ``disturbance``
TABLE_COLUMNS = ("source", "controller", "equation", "model_error", "disturbance", "status",
                 *METRIC_COLUMNS)

#: Dyrhaug et al. (2023), Table 2 (Section 6): steady-state end-effector pose error two-norms under
#: a 40 % error in M and C and f = 1. The paper gives no energy numbers (NaN here).
PAPER_TABLE2 = {
    "standard": (1.56, 1.65, 0.60, 1.03e-2, 1.09e-2, 4.16e-4),
    "hydrodynamic": (1.50, 1.61, 0.78, 1.03e-2, 1.08e-2, 3.81e-4),
    "smc": (0.07, 0.16, 0.15, 0.13e-2, 0.16e-2, 1.25e-4),
    "csma": (0.24, 0.30, 0.23, 0.16e-2, 0.18e-2, 0.86e-4),
}

#: swept keys the fixed columns already show
COVERED = ("controller", "controller.name", "model_error", "model_error.name", "disturbance",
            "disturbance.name")
COLOURS = {"standard": "C0", "hydrodynamic": "C1", "smc": "C2", "csma": "C3"}
STYLES = ("-", "--", ":", "-.")


# ---------------------------------------------------------------------------- reading jobs
@dataclass
class Job:
    dir: Path
    config: dict  # resolved job config
    overrides: dict[str, str]  # key -> value, hydra.* excluded
    metrics: dict
    num: int

    @property
    def controller(self) -> str:
        return str(self.metrics.get("controller") or dotted_get(self.config, "controller.name")
                   or "?")


def dotted_get(d: dict, dotted: str, default: Any = None) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return default
        d = d[part]
    return d


def _parse_overrides(lines: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in lines:
        line = str(line)
        if line.startswith("~") or "=" not in line:
            continue
        key, value = line.split("=", 1)
        key = key.lstrip("+")
        if key.startswith("hydra.") or key.startswith("hydra/"):
            continue
        out[key] = value
    return out


class FileCache:
    """Parsed files kept between reads, each keyed by its path and (inode, size, mtime): a file
    written again (atomically, so a new inode) is parsed again. The sweep's figure worker
    (:mod:`benchmarks.sweep.worker`) reads each job's files as the job ends, so that the
    aggregation at the sweep's end parses only what changed; the results are the same as
    reading every file at the end."""

    def __init__(self) -> None:
        self._files: dict[str, tuple[tuple[int, int, int], Any]] = {}

    def get(self, path: Path, parse, fresh: bool = True) -> Any:
        """``parse(path)``, or its kept result if ``path`` is unchanged (a deep copy unless
        ``fresh=False``: for results nobody modifies, e.g. the time-series frames)."""
        st = os.stat(path)
        key = (st.st_ino, st.st_size, st.st_mtime_ns)
        kept = self._files.get(str(path))
        if kept is None or kept[0] != key:
            kept = (key, parse(path))
            self._files[str(path)] = kept
        return copy.deepcopy(kept[1]) if fresh else kept[1]


def read_cached(cache: FileCache | None, path: Path, parse, fresh: bool = True) -> Any:
    return parse(path) if cache is None else cache.get(path, parse, fresh)


def _json_file(path: Path) -> Any:
    return json.loads(Path(path).read_text())


def _yaml_container(path: Path) -> Any:
    """A plain YAML file (``.hydra/overrides.yaml``: a list of strings) as Python values, by
    PyYAML's C loader where there is one (OmegaConf's parse costs ~10x more per job)."""
    import yaml

    return yaml.load(Path(path).read_text(), Loader=getattr(yaml, "CSafeLoader",
                                                             yaml.SafeLoader))


def _config_file(path: Path) -> dict:
    raw = OmegaConf.load(path)
    try:
        return OmegaConf.to_container(raw, resolve=True)
    except Exception:  # an interpolation only Hydra could resolve
        return OmegaConf.to_container(raw, resolve=False)


#: ``hydra.job.num`` in a job's ``.hydra/hydra.yaml`` as Hydra writes it (OmegaConf.save)
_JOB_NUM = re.compile(r"^  job:\n(?:    .*\n|      .*\n)*?    num: (\d+)$", re.M)


def _job_num_file(path: Path) -> int | None:
    """``hydra.job.num`` of a hydra.yaml: read from its text where it has Hydra's layout (a
    parse of the whole file costs ~0.1 s per job, minutes for a 1000-run study), else
    parsed."""
    m = _JOB_NUM.search(Path(path).read_text())
    if m is not None:
        return int(m.group(1))
    num = OmegaConf.select(OmegaConf.load(path), "hydra.job.num", default=None)
    return None if num is None else int(num)


def _load_config(job_dir: Path, metrics: dict, cache: FileCache | None = None) -> dict:
    cfg = dotted_get(metrics, "provenance.config")
    if isinstance(cfg, dict):
        return cfg
    return read_cached(cache, job_dir / ".hydra" / "config.yaml", _config_file)


def _job_num(job_dir: Path, fallback: int, cache: FileCache | None = None) -> int:
    try:
        num = read_cached(cache, job_dir / ".hydra" / "hydra.yaml", _job_num_file)
        return fallback if num is None else num
    except Exception:
        return int(job_dir.name) if job_dir.name.isdigit() else fallback


def load_job(job_dir: Path, fallback_num: int, cache: FileCache | None = None) -> Job:
    """The :class:`Job` of one job dir (``fallback_num``: its number where its hydra.yaml
    gives none); ``cache``: a :class:`FileCache` to read its files through."""
    jd = Path(job_dir)
    mfile = jd / "metrics.json"
    if mfile.is_file():
        metrics = read_cached(cache, mfile, _json_file)
        metrics = {k: (math.nan if v is None and k in METRIC_COLUMNS else v)
                   for k, v in metrics.items()}
    else:
        metrics = {k: math.nan for k in METRIC_COLUMNS}
        metrics.update(status="missing", message="no metrics.json: the job did not finish")
    ofile = jd / ".hydra" / "overrides.yaml"
    ov = read_cached(cache, ofile, _yaml_container) if ofile.is_file() else []
    return Job(jd, _load_config(jd, metrics, cache), _parse_overrides(ov or []), metrics,
               _job_num(jd, fallback_num, cache))


def load_jobs(root: str | Path, cache: FileCache | None = None) -> list[Job]:
    """Every job dir under ``root`` (``root`` itself included), in job-number order;
    ``cache``: a :class:`FileCache` to read the files through (same jobs, fewer parses)."""
    root = Path(root)
    dirs = sorted({p.parent.parent for p in root.rglob(".hydra/config.yaml")})
    jobs = [load_job(jd, i, cache) for i, jd in enumerate(dirs)]
    jobs.sort(key=lambda j: (j.num, str(j.dir)))
    return jobs


def swept_keys(jobs: list[Job]) -> list[str]:
    """Override keys whose value differs between jobs, in first-seen order."""
    keys: list[str] = []
    for j in jobs:
        keys += [k for k in j.overrides if k not in keys]
    return [k for k in keys if len({j.overrides.get(k) for j in jobs}) > 1]


#: override keys that do not change the experiment (output, resume) or that only select a
#: preset whose keys show on their own (``experiment``)
NOT_EXPERIMENT = ("quiet", "resume", "experiment", "results")


def experiment_keys(jobs: list[Job]) -> list[str]:
    """Override keys of any job that change the experiment, in first-seen order: every key on
    the command line or in the sweep except ``hydra.*`` and :data:`NOT_EXPERIMENT`, whether
    its value differs between jobs or not (a row run with ``scenario.tasks=[...]`` must not sit
    beside the paper's row as if it were the paper's experiment)."""
    keys: list[str] = []
    for j in jobs:
        keys += [k for k in j.overrides
                 if k not in keys and k.split(".")[0] not in NOT_EXPERIMENT]
    return keys


def display_value(value: str) -> str:
    """An override's value as a table cell: a list ``[a,b,c]`` as ``a, b, c``; else as is."""
    v = str(value).strip()
    if len(v) >= 2 and v[0] == "[" and v[-1] == "]":
        return ", ".join(p.strip().strip("'\"") for p in v[1:-1].split(",") if p.strip())
    return v


def law_rank(name: str) -> tuple[int, str]:
    return (LAW_ORDER.index(name), "") if name in LAW_ORDER else (len(LAW_ORDER), name)


def equation_of(name: str) -> str:
    if name in EQUATIONS:
        return EQUATIONS[name]
    try:
        from vmsctl.control.laws import LAWS

        return getattr(LAWS.get(name), "equation", "") or ""
    except ImportError:
        return ""


def write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`vmsctl.jobs.jobfiles.write_atomic`)."""
    write_atomic(path, text.encode("utf-8"))
