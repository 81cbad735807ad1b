"""The exit status of a multirun (``python -m benchmarks.run -m ...``).

A job never stops the sweep (:mod:`benchmarks.run`): a job that raised, or was given invalid
input, is recorded with status ``failed`` and the other jobs run. At the sweep's end
(:class:`benchmarks.sweep.aggregate.AggregateCallback`) :func:`settle` reads the status of every job
of the sweep dir and prints one summary line per kind of job that did not give a result:

- ``vmsctl: 2 of 4 jobs failed: job 2 (controller.kp=-1): ConfigError: ...; job 3 (...)``:
  the process then exits 1;
- ``diverged`` and ``lost`` runs are results (exit 0; they are listed on one line too), unless
  ``hydra.callbacks.aggregate.fail_on_diverged=true``: then they count like failed jobs.

:func:`exit_code` gives the status that :func:`benchmarks.run.cli` ends the process with.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

__all__ = ["job_statuses", "verdict", "settle", "exit_code", "NOT_RESULTS", "NOT_OK_RESULTS"]

#: statuses of jobs that gave no result (exit 1)
NOT_RESULTS = ("failed", "missing")
#: statuses of results that are not ``ok`` (exit 1 only with fail_on_diverged)
NOT_OK_RESULTS = ("diverged", "lost")

_pending: list[int] = []


def job_statuses(sweep_dir: Path) -> list[tuple[str, str, str, list[str]]]:
    """``(job, status, message, overrides)`` per job dir of ``sweep_dir`` (a dir with
    ``.hydra/``), in job order; a job dir without a readable ``metrics.json`` is
    ``missing``."""
    out = []
    dirs = [p.parent.parent for p in Path(sweep_dir).glob("*/.hydra/config.yaml")]
    for d in sorted(dirs, key=lambda p: (not p.name.isdigit(), int(p.name) if p.name.isdigit()
                                         else 0, p.name)):
        try:
            m = json.loads((d / "metrics.json").read_text())
            status, message = str(m.get("status")), str(m.get("message") or "")
            overrides = [str(o) for o in m.get("overrides") or ()]
        except (OSError, ValueError):
            status, message, overrides = "missing", "no readable metrics.json", []
        out.append((d.name, status, message, overrides))
    return out


def _describe(job: str, message: str, overrides: list[str]) -> str:
    over = f" ({' '.join(overrides)})" if overrides else ""
    text = " ".join(message.split())
    return f"job {job}{over}" + (f": {text[:200]}" if text else "")


def verdict(statuses, fail_on_diverged: bool = False) -> tuple[int, list[str]]:
    """The sweep's exit code and its summary lines (module docstring); each job is named by
    its number and the overrides that set it apart (those not shared by every job)."""
    n = len(statuses)
    shared = set.intersection(*(set(o) for *_, o in statuses)) if statuses else set()
    statuses = [(j, st, msg, [x for x in o if x not in shared]) for j, st, msg, o in statuses]
    lines, code = [], 0
    bad = [s for s in statuses if s[1] in NOT_RESULTS]
    if bad:
        code = 1
        lines.append(f"vmsctl: {len(bad)} of {n} jobs failed: "
                     + "; ".join(_describe(j, msg, o) for j, _, msg, o in bad))
    for status in NOT_OK_RESULTS:
        these = [s for s in statuses if s[1] == status]
        if not these:
            continue
        if fail_on_diverged:
            code = 1
        what = ("counted as failures (fail_on_diverged=true)" if fail_on_diverged
                else "results, exit 0 (hydra.callbacks.aggregate.fail_on_diverged=true "
                     "fails the sweep on them)")
        lines.append(f"vmsctl: {len(these)} of {n} jobs {status}, {what}: "
                     + "; ".join(_describe(j, msg, o) for j, _, msg, o in these))
    return code, lines


def settle(sweep_dir: Path, fail_on_diverged: bool = False) -> int:
    """Print the summary lines of ``sweep_dir`` on stderr and remember its exit code for
    :func:`exit_code`; returns it."""
    code, lines = verdict(job_statuses(sweep_dir), fail_on_diverged)
    for line in lines:
        print(line, file=sys.stderr, flush=True)
    _pending.append(code)
    return code


def exit_code() -> int:
    """The exit status of the multiruns settled in this process (0 without any); clears it."""
    code = max(_pending, default=0)
    _pending.clear()
    return code
