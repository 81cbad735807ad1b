"""A single run of ``python -m benchmarks.run`` through Hydra's Compose API: one composition.

``@hydra.main`` composes the whole config twice for a single run: once only to read
``hydra.mode`` (``run`` or ``multirun``), then for the run. :func:`run` composes it once with
the public Compose API (:func:`hydra.initialize_config_dir`, :func:`hydra.compose` with
``return_hydra_config=True``) and runs the job as Hydra's run mode does: Hydra's logging, the
callbacks' ``on_run_start`` / ``on_run_end``, and :func:`hydra.core.utils.run_job` (the job
dir, ``.hydra/`` with config.yaml, hydra.yaml and overrides.yaml, the job's logging, the
callbacks' ``on_job_start`` / ``on_job_end``). Only a command line of overrides takes this
way (:func:`eligible`); flags (``-m``, ``--cfg``, ``--info``, ``-cp``, ...), ``hydra.mode``
and ``hydra.searchpath`` go through ``@hydra.main``.
"""

from __future__ import annotations

from typing import Any

__all__ = ["eligible", "run"]

#: overrides that can change the run mode or where configs come from
_MODE_KEYS = ("hydra.mode", "hydra.searchpath")


def eligible(argv: list[str]) -> bool:
    """Whether ``argv`` is overrides only (no flag, nothing that may set the mode)."""
    return not any(a.startswith("-") or a.lstrip("+~").startswith(_MODE_KEYS) for a in argv)


class _Callbacks:
    """The run's Hydra callbacks (``hydra.callbacks``, instantiated as Hydra does), each event
    passed to every one: ``on_run_end`` and ``on_job_end`` in reverse order, as Hydra's."""

    def __init__(self, cfg) -> None:
        from hydra.utils import instantiate

        self._all = [instantiate(c) for c in (cfg.hydra.callbacks or {}).values()]

    def _call(self, name: str, reverse: bool, **kwargs: Any) -> None:
        for cb in reversed(self._all) if reverse else self._all:
            getattr(cb, name)(**kwargs)

    def on_run_start(self, **kw: Any) -> None:
        self._call("on_run_start", False, **kw)

    def on_run_end(self, **kw: Any) -> None:
        self._call("on_run_end", True, **kw)

    def on_job_start(self, **kw: Any) -> None:
        self._call("on_job_start", False, **kw)

    def on_job_end(self, **kw: Any) -> None:
        self._call("on_job_end", True, **kw)


def run(task_function, argv: list[str], config_dir: str, config_name: str = "config",
        job_name: str = "run") -> None:
    """Run ``task_function`` on the config ``argv`` composes, as ``@hydra.main``'s run mode
    does (``hydra.mode=RUN``: a config file of ``config_dir`` that sets ``hydra.mode`` is
    not one of vmsctl's, and a command line that does goes through ``@hydra.main``)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.utils import configure_log, run_job, setup_globals
    from hydra.types import HydraContext

    setup_globals()
    with initialize_config_dir(config_dir=config_dir, version_base="1.3", job_name=job_name):
        # hydra.mode=RUN last among the overrides, as @hydra.main adds it (hydra.yaml's
        # overrides.hydra list is the same)
        cfg = compose(config_name, overrides=[*argv, "hydra.mode=RUN"],
                      return_hydra_config=True)
        configure_log(cfg.hydra.hydra_logging, cfg.hydra.verbose)
        callbacks = _Callbacks(cfg)
        callbacks.on_run_start(config=cfg, config_name=config_name)
        ret = run_job(hydra_context=HydraContext(
            config_loader=GlobalHydra.instance().config_loader(), callbacks=callbacks),
            task_function=task_function, config=cfg, job_dir_key="hydra.run.dir",
            job_subdir_key=None)
        callbacks.on_run_end(config=cfg, config_name=config_name, job_return=ret)
        _ = ret.return_value  # the task's exception, raised as @hydra.main raises it
