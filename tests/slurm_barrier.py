"""Two Slurm array tasks of ``benchmarks.tune.study`` that both run trials, deterministically.

Without a barrier, which task runs the study's trials depends on the machine's load: a task
that Slurm starts, or that finishes the reference runs, a few trials' time after the other
finds the study full (``tune.n_trials`` reached) and contributes nothing, and
``test_two_slurm_workers_share_one_study`` fails once in a while. :func:`tune_main` runs
``benchmarks.tune.study.main`` with one change: a worker's first trial starts only once every task's
worker is inside its own first trial (a file per arrival in ``barrier_dir``), so each task has
asked at least one trial before any task asks a second. A task that does not arrive within
``timeout_s`` (Slurm left it pending) fails with a message saying so. Pickled by value
(``cloudpickle.register_pickle_by_value``) so the Slurm job needs no path to ``tests/``.
"""

from __future__ import annotations

import time
from pathlib import Path


def arrive_and_wait(barrier_dir: Path, index: int, n: int, timeout_s: float) -> None:
    """Mark task ``index`` arrived and wait until ``n`` tasks have (TimeoutError if not)."""
    barrier_dir.mkdir(parents=True, exist_ok=True)
    (barrier_dir / f"task{index}").touch()
    t0 = time.monotonic()
    while len(list(barrier_dir.glob("task*"))) < n:
        if time.monotonic() - t0 > timeout_s:
            here = sorted(p.name for p in barrier_dir.glob("task*"))
            raise TimeoutError(f"only {here} of {n} tune tasks reached their first trial in "
                               f"{timeout_s:.0f} s (is a task still pending in squeue?)")
        time.sleep(0.05)


def tune_main(args: list[str], barrier_dir: str, index: int, n: int,
              timeout_s: float = 300.0) -> int:
    """``benchmarks.tune.study.main(args)`` whose worker waits at the barrier before its first
    trial's run (module docstring; with ``tune.n_jobs=1`` the trials run in this process
    through ``tune.run_metrics``, looked up at each call by ``tune.study_loop``)."""
    from benchmarks.tune import study as tune

    real_loop, real_run = tune.study_loop, tune.run_metrics

    def run_after_barrier(container: dict) -> dict:
        if not state["arrived"]:
            state["arrived"] = True
            arrive_and_wait(Path(barrier_dir), index, n, timeout_s)
        return real_run(container)

    def study_loop(*a):
        tune.run_metrics = run_after_barrier  # the trials only, not the reference runs
        try:
            return real_loop(*a)
        finally:
            tune.run_metrics = real_run

    state = {"arrived": False}
    tune.study_loop = study_loop
    try:
        return tune.main(args)
    finally:
        tune.study_loop = real_loop
