"""A sweep's progress: one line per percent of its jobs, with runs per minute and the ETA.

A Hydra callback (``conf/config.yaml``: ``hydra.callbacks.progress``), so it works under any
launcher that runs Hydra's job callbacks (basic, joblib, Slurm). The sweep's start
(:meth:`ProgressCallback.on_multirun_start`, in the launching process) writes
``<sweep dir>/.progress/start.json``: the number of jobs
(:func:`benchmarks.sweep.aggregate.expected_jobs`), the wall-clock start and the jobs already
finished (e.g. by an earlier run of the same command that was killed). Each job's end
(:meth:`ProgressCallback.on_job_end`, in whichever process ran the job) counts the job dirs
holding a ``metrics.json`` (the file a job writes last, :mod:`benchmarks.run`) and, the first
time the count reaches a new whole percent, prints::

    [sweep] 37% (370/1000 runs) 41.5 runs/min, ETA 15.2 min

on stderr (also with ``quiet=true``). "The first time" is decided by an exclusive create of
``.progress/<percent>`` (``O_CREAT | O_EXCL``), so two workers ending together print one line.
Runs per minute count the jobs finished since this start (a resumed sweep's skipped jobs are
counted as done, not as speed). A sweep whose size is unknown (another sweeper) prints nothing.

**A worker ends with its sweep.** joblib's workers (loky) outlive a launching process killed
with SIGKILL: they would go on running their job, writing into a job dir that the same command
run again runs too. The sweep's start records its process id (:data:`SWEEP_PID_ENV`, inherited
by workers started after it); a job's start in another process whose parent that is starts
:func:`end_with_parent` once per process: a daemon thread that ends the process
(``os._exit``) as soon as its parent is gone (``os.getppid()`` changes). Its job then has no
``metrics.json`` (results are written atomically, that file last) and runs again.
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

__all__ = ["ProgressCallback", "count_finished", "progress_line", "end_with_parent",
           "START_FILE", "SWEEP_PID_ENV"]

#: the sweep's start record, relative to the sweep dir
START_FILE = Path(".progress") / "start.json"
#: the launching process's id, set at the sweep's start (inherited by its workers)
SWEEP_PID_ENV = "VMSCTL_SWEEP_PID"
#: seconds between a worker's checks of its parent
PARENT_POLL_S = 0.2
_watching: list[int] = []


def count_finished(sweep_dir: Path, depth: int = 1) -> int:
    """Job dirs ``depth`` levels below ``sweep_dir`` that hold a ``metrics.json``."""
    return sum(1 for _ in Path(sweep_dir).glob("*/" * depth + "metrics.json"))


def progress_line(done: int, total: int, new: int, elapsed_s: float) -> str:
    """``[sweep] P% (done/total runs) R runs/min, ETA E min`` (rate from the ``new`` runs
    finished in ``elapsed_s``)."""
    pct = 100 * done // total
    rate = new / elapsed_s * 60.0 if elapsed_s > 0 and new > 0 else math.nan
    eta = (total - done) / rate if rate > 0 else math.nan
    eta_s = "nan" if not math.isfinite(eta) else f"{eta:.1f} min"
    return f"[sweep] {pct}% ({done}/{total} runs) {rate:.1f} runs/min, ETA {eta_s}"


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data))
    os.replace(tmp, path)


def end_with_parent(parent: int, poll_s: float = PARENT_POLL_S) -> bool:
    """Start (once per process) a daemon thread that ends this process when its parent
    ``parent`` is gone; False if this process's parent is not ``parent``."""
    if os.getppid() != parent:
        return False
    if _watching:
        return True
    _watching.append(parent)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        print(f"vmsctl: the sweep's process {parent} is gone: worker {os.getpid()} ends",
              file=sys.stderr, flush=True)
        os._exit(1)

    threading.Thread(target=watch, name="vmsctl-end-with-parent", daemon=True).start()
    return True


class ProgressCallback(Callback):
    """See the module docstring."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        from benchmarks.sweep.aggregate import expected_jobs

        os.environ[SWEEP_PID_ENV] = str(os.getpid())

        total = expected_jobs(config)
        sweep = Path(str(config.hydra.sweep.dir))
        prog = sweep / START_FILE.parent
        try:
            prog.mkdir(parents=True, exist_ok=True)
            for f in prog.iterdir():  # an earlier run's percent marks
                if f.name.isdigit():
                    f.unlink(missing_ok=True)
            depth = _depth(config)
            _write_json(sweep / START_FILE, {"total": total, "t0": time.time(), "depth": depth,
                                            "done0": count_finished(sweep, depth)})
        except OSError as exc:
            print(f"vmsctl: no progress lines for {sweep} ({exc})", file=sys.stderr)

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        pid = os.environ.get(SWEEP_PID_ENV, "")
        if pid.isdigit() and int(pid) != os.getpid():  # a worker of the sweep's process
            end_with_parent(int(pid))

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        sweep = Path(str(OmegaConf.select(config, "hydra.sweep.dir")))
        try:
            start = json.loads((sweep / START_FILE).read_text())
        except (OSError, ValueError):
            return
        total = start.get("total")
        if not isinstance(total, int) or total <= 0:
            return
        done = min(count_finished(sweep, int(start.get("depth", 1))), total)
        pct = 100 * done // total
        if pct <= 0:
            return
        try:
            os.close(os.open(sweep / START_FILE.parent / str(pct),
                             os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            return
        except OSError:
            return
        line = progress_line(done, total, done - int(start.get("done0", 0)),
                             time.time() - float(start["t0"]))
        print(line, file=sys.stderr, flush=True)


def _depth(config: DictConfig) -> int:
    """How many levels below the sweep dir a job dir is (``hydra.sweep.subdir``'s parts)."""
    sweep = OmegaConf.to_container(config.hydra.sweep, resolve=False)  # subdir: ${...}
    return max(1, len(Path(str(sweep.get("subdir") or "0")).parts))
