"""A Hydra launcher whose worker processes stay warm across a sweep's jobs
(``hydra/launcher=warm``, ``hydra.launcher.n_jobs``).

Built on Hydra's public Launcher plugin interface (:class:`hydra.plugins.launcher.Launcher`,
:func:`hydra.core.utils.run_job`, :class:`hydra.core.utils.JobReturn`) and
:class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method (no fork).

- **Warm workers**: ``n_jobs`` processes are started once per sweep (at its first batch) and
  run every job of it, one after another. Each worker imports the task's module, Hydra's
  global state (:meth:`hydra.core.singleton.Singleton.get_state`) and the sweep's callbacks
  once, then calls ``warm_up`` (a ``module:function`` name, e.g.
  ``benchmarks.sweep.warm:load_compiled``, which loads the compiled kernels) once, while this
  process composes the jobs' configs. A job then pays only its own run: no interpreter
  start, no import, no numba load.
- **Composition** of each job's config (``hydra_context.config_loader.load_sweep_config``, as
  the basic and joblib launchers do) happens in this process, so the worker receives a
  finished config; the jobs' ``hydra.job.id`` / ``num`` are those the basic launcher gives.
- **A failed job** (the task raised) comes back as a ``JobReturn`` with status FAILED and the
  exception, as with the basic launcher. **A worker that died** (killed, crashed) breaks the
  pool (:class:`~concurrent.futures.ProcessPoolExecutor` then ends every worker): each job
  that had started (its ``.hydra/`` exists) is run again alone in a fresh pool, and where
  its worker dies again it is reported FAILED (``RuntimeError: worker process died while
  running the job``; ``record_failed``, if set, records it and the job counts as completed
  with that record); the jobs not started run in a fresh pool.
- **No orphans**: each worker holds the read end of a pipe whose only write end is this
  process's; when this process dies (``kill -9``: the system closes it) or is interrupted
  (Ctrl-C: the launcher closes it before the ``KeyboardInterrupt`` goes on), the workers see
  the pipe's end and exit at once, whatever job they run. (A ``multiprocessing.Event`` would
  not do: setting it waits for every waiter to wake, and a killed waiter never does.)
"""

from __future__ import annotations

import importlib
import inspect
import logging
import os
import pickle
import signal
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra.core.singleton import Singleton
from hydra.core.utils import (
    JobReturn,
    JobStatus,
    configure_log,
    filter_overrides,
    run_job,
    setup_globals,
)
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

log = logging.getLogger(__name__)


#: exit status of a worker that ends because its parent died or asked it to stop
_ORPHAN_EXIT = 3


# ------------------------------------------------------------------- the worker's side
_WORKER: dict[str, Any] = {}


def _watch_parent(lifeline) -> None:
    """End this worker (``os._exit``) once the parent's end of ``lifeline`` is closed."""
    try:
        while True:
            lifeline.recv()
    except (EOFError, OSError):
        os._exit(_ORPHAN_EXIT)


def _init_worker(payload: bytes, lifeline) -> None:
    """Once per worker: Hydra's globals and singletons, the task function, the callbacks,
    the warm-up; and the thread that ends the worker with its parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C: the parent stops the workers
    threading.Thread(target=_watch_parent, args=(lifeline,), daemon=True).start()
    state = pickle.loads(payload)
    setup_globals()
    Singleton.set_state(state["singletons"])
    _WORKER["task"] = _resolve_task(state["task"])
    _WORKER["context"] = state["context"]
    if state["warm_up"]:
        _call_named(state["warm_up"])


def _run_in_worker(config: DictConfig) -> JobReturn:
    """One job in a warm worker: :func:`hydra.core.utils.run_job` on its composed config."""
    ret = run_job(hydra_context=_WORKER["context"], config=config,
                  task_function=_WORKER["task"], job_dir_key="hydra.sweep.dir",
                  job_subdir_key="hydra.sweep.subdir")
    if ret.status == JobStatus.FAILED:
        try:
            pickle.dumps(ret._return_value)
        except Exception:  # an exception that does not pickle comes back as its text
            ret.return_value = RuntimeError(repr(ret._return_value))
            ret.status = JobStatus.FAILED
    return ret


def _call_named(name: str) -> Any:
    """Call the function named ``module:function`` (or ``module.function``)."""
    module, _, func = name.partition(":") if ":" in name else name.rpartition(".")
    return getattr(importlib.import_module(module), func)()


# ------------------------------------------------------------------- the task function
def _task_reference(task_function: TaskFunction) -> tuple[str, str] | bytes:
    """How a worker finds ``task_function``: its module and name where that module's
    attribute (unwrapped, e.g. a ``@hydra.main`` function) is it, else the function pickled
    by value (cloudpickle)."""
    module = getattr(task_function, "__module__", None)
    name = getattr(task_function, "__qualname__", "")
    try:
        found = importlib.import_module(module)
        for part in name.split("."):
            found = getattr(found, part)
        if inspect.unwrap(found) is task_function:
            return (module, name)
    except (ImportError, AttributeError, TypeError, ValueError):
        pass
    import cloudpickle

    return cloudpickle.dumps(task_function)


def _resolve_task(ref: tuple[str, str] | bytes) -> TaskFunction:
    if isinstance(ref, bytes):
        return pickle.loads(ref)
    found = importlib.import_module(ref[0])
    for part in ref[1].split("."):
        found = getattr(found, part)
    return inspect.unwrap(found)


# ------------------------------------------------------------------- the launcher
class WarmLauncher(Launcher):
    """``hydra/launcher=warm``: a sweep's jobs in ``n_jobs`` warm worker processes (module
    docstring). ``n_jobs`` -1: one per CPU."""

    def __init__(self, n_jobs: int = 2, warm_up: str | None = None,
                 record_failed: str | None = None) -> None:
        self.n_jobs = int(n_jobs) if int(n_jobs) > 0 else (os.cpu_count() or 1)
        self.warm_up = warm_up
        self.record_failed = record_failed
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None
        self._pool = None  # a concurrent.futures.ProcessPoolExecutor
        self._lifeline = None  # (read end, write end) of the workers' pipe

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:
        self.config, self.task_function, self.hydra_context = config, task_function, \
            hydra_context

    # -- the pool
    def _start_pool(self):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("spawn")
        self._lifeline = ctx.Pipe(duplex=False)
        import cloudpickle  # Hydra's state holds closures (OmegaConf's resolvers), as joblib's

        payload = cloudpickle.dumps({"singletons": Singleton.get_state(),
                                "task": _task_reference(self.task_function),
                                "context": self.hydra_context, "warm_up": self.warm_up})
        self._pool = ProcessPoolExecutor(self.n_jobs, mp_context=ctx, initializer=_init_worker,
                                         initargs=(payload, self._lifeline[0]))
        return self._pool

    def close(self) -> None:
        """Stop the workers now (the running jobs end with them) and forget the pool."""
        if self._lifeline is not None:
            for end in self._lifeline:
                end.close()
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._pool = self._lifeline = None

    # -- the jobs
    def _compose(self, overrides: Sequence[str], idx: int) -> DictConfig:
        cfg = self.hydra_context.config_loader.load_sweep_config(self.config, list(overrides))
        with open_dict(cfg):
            cfg.hydra.job.id = f"{cfg.hydra.job.name}_{idx}"
            cfg.hydra.job.num = idx
        return cfg

    def launch(self, job_overrides: Sequence[Sequence[str]],
               initial_job_idx: int) -> Sequence[JobReturn]:
        setup_globals()
        assert self.config is not None and self.hydra_context is not None
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        sweep_dir = Path(str(self.config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        log.info(f"WarmLauncher(n_jobs={self.n_jobs}) is launching {len(job_overrides)} jobs")
        log.info(f"Launching jobs, sweep output dir : {sweep_dir}")
        configs: dict[int, DictConfig] = {}
        futures: dict[Any, int] = {}
        unsubmitted: list[int] = []
        try:
            self._pool_or_new()
            for i, overrides in enumerate(job_overrides):
                log.info(f"\t#{initial_job_idx + i} : {' '.join(filter_overrides(overrides))}")
                configs[i] = self._compose(overrides, initial_job_idx + i)
                if unsubmitted:  # the pool broke: the rest waits for _collect's new pool
                    unsubmitted.append(i)
                else:
                    unsubmitted = self._submit(futures, configs, [i])
            return self._collect(futures, configs, unsubmitted)
        except BaseException:
            self.close()
            raise

    def _submit(self, futures: dict, configs: dict[int, DictConfig], jobs: list[int]
                ) -> list[int]:
        """Submit ``jobs`` to the pool (a new one where none is open); returns those the pool
        took no more (it broke: a worker died)."""
        from concurrent.futures.process import BrokenProcessPool

        for k, i in enumerate(jobs):
            try:
                futures[self._pool_or_new().submit(_run_in_worker, configs[i])] = i
            except BrokenProcessPool:
                return jobs[k:]
        return []

    def _collect(self, futures: dict, configs: dict[int, DictConfig],
                 unsubmitted: list[int]) -> list[JobReturn]:
        """Every job's JobReturn in order. Where the pool broke (a worker died), each job
        that had started runs again alone (:meth:`_run_alone`), the others in a new pool."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        results: dict[int, JobReturn] = {}
        retry = list(unsubmitted)
        while futures or retry:
            broken: list[int] = []
            if futures:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = futures.pop(fut)
                    try:
                        results[i] = fut.result()
                    except BrokenProcessPool:
                        broken.append(i)
            if broken or (retry and not futures):
                broken += [futures.pop(f) for f in list(futures)] + retry
                self.close()
                started = [i for i in sorted(broken) if _job_started(configs[i])]
                for i in started:
                    results[i] = self._run_alone(configs[i])
                retry = self._submit(futures, configs, sorted(set(broken) - set(started)))
        return [results[i] for i in sorted(results)]

    def _run_alone(self, config: DictConfig) -> JobReturn:
        """A job that was running when its pool broke (a worker died: the pool ends every
        worker), run again alone in a fresh pool: its JobReturn, or :meth:`_died`'s where
        its worker dies again."""
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self._start_pool().submit(_run_in_worker, config).result()
        except BrokenProcessPool:
            return self._died(config)
        finally:
            self.close()

    def _pool_or_new(self):
        return self._pool or self._start_pool()

    def _died(self, config: DictConfig) -> JobReturn:
        """The JobReturn of a job whose worker died while it ran (and its record, where
        ``record_failed`` names a function ``(out_dir, container, message, overrides)``)."""
        overrides = list(OmegaConf.to_container(config.hydra.overrides.task))
        message = (f"RuntimeError: worker process died while running the job "
                   f"({' '.join(overrides)})")
        log.error(message)
        task_cfg = OmegaConf.masked_copy(config, [k for k in config if k != "hydra"])
        if not self.record_failed:
            ret = JobReturn(overrides=overrides, cfg=task_cfg, status=JobStatus.FAILED)
            ret.return_value = RuntimeError(message)
            ret.status = JobStatus.FAILED
            return ret
        try:
            container = OmegaConf.to_container(task_cfg, resolve=True)
        except Exception:  # an interpolation that does not resolve: record it unresolved
            container = OmegaConf.to_container(task_cfg, resolve=False)
        module, _, func = self.record_failed.partition(":")
        metrics = getattr(importlib.import_module(module), func)(
            _job_dir(config), container, message, overrides)
        return JobReturn(overrides=overrides, cfg=task_cfg, hydra_cfg=config,
                         working_dir=os.getcwd(), task_name=str(config.hydra.job.name),
                         status=JobStatus.COMPLETED, _return_value=metrics)


def _job_dir(config: DictConfig) -> Path:
    return Path(str(config.hydra.sweep.dir)) / str(OmegaConf.select(config, "hydra.sweep.subdir"))


def _job_started(config: DictConfig) -> bool:
    """Whether run_job got as far as the job's ``.hydra/`` (the worker started it)."""
    sub = OmegaConf.select(config, "hydra.output_subdir")
    return (_job_dir(config) / str(sub or ".hydra")).exists()
