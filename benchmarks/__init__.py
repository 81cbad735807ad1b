"""Hydra entry points of vmsctl: run one experiment (``benchmarks.run``), aggregate a sweep into
Table 2 and Figs. 1-2 (``benchmarks.sweep.aggregate``).

Importing this package registers the structured-config schemas in Hydra's ConfigStore (see
:func:`register_configs`), so ``conf/config.yaml`` (and a test composing it) finds them.
"""

from __future__ import annotations

from hydra.core.config_store import ConfigStore

from vmsctl import moved
from vmsctl.jobs.compose import CONF_DIR, GROUP_SCHEMAS, register_schemas

#: the commands ``python -m benchmarks.<name>`` -> the module that runs them (besides ``run`` and
#: ``doctor``, here, and the packages ``tune`` and ``perf``, whose ``__main__`` runs them):
#: :mod:`vmsctl.moved` answers for these paths, so each command, and an import of its old path,
#: gives that module (issue 25's re-layout; docs/design.md, "Layers")
COMMANDS = {
    "benchmarks.aggregate": "benchmarks.sweep.aggregate",
    "benchmarks.baseline": "benchmarks.gate.baseline",
    "benchmarks.claims": "benchmarks.sweep.claims",
    "benchmarks.compare": "benchmarks.sweep.compare",
    "benchmarks.cross_plant": "benchmarks.sweep.cross_plant",
    "benchmarks.perf_laws": "benchmarks.perf.laws",
    "benchmarks.plant_gains": "benchmarks.tune.plant_gains",
    "benchmarks.regress": "benchmarks.gate.regress",
    "benchmarks.render": "benchmarks.viz.render",
    "benchmarks.replay": "benchmarks.viz.replay",
    "benchmarks.report": "benchmarks.sweep.report",
    "benchmarks.results": "benchmarks.sweep.results",
    "benchmarks.robustness": "benchmarks.sweep.robustness",
    "benchmarks.scenario_check": "benchmarks.tune.scenario_check",
    "benchmarks.start_demand": "benchmarks.tune.start_demand",
    "benchmarks.stats": "benchmarks.sweep.stats",
    "benchmarks.tune_report": "benchmarks.tune.report",
    "benchmarks.tune_shipped": "benchmarks.tune.shipped",
}
#: the other module paths before the re-layout -> their modules now
MOVED = {
    "benchmarks.figures": "benchmarks.sweep.figures",
    "benchmarks.report_html": "benchmarks.sweep.report_html",
    "benchmarks.sweep_exit": "benchmarks.sweep.exit_status",
    "benchmarks.tracking": "benchmarks.sweep.tracking",
    "benchmarks.playback": "benchmarks.viz.playback",
    "benchmarks.startup_phases": "benchmarks.perf.startup_phases",
}
moved.alias({**COMMANDS, **MOVED})

__all__ = ["CONF_DIR", "GROUP_SCHEMAS", "register_configs"]


def register_configs() -> None:
    """Store the schemas (:func:`vmsctl.jobs.compose.register_schemas`: ``config_schema``, the
    schema
    of ``config.yaml``, and ``<group>/schema_<group>``) and the launcher defaults. Idempotent."""
    register_schemas()
    cs = ConfigStore.instance()
    _joblib_two_jobs(cs)
    _submitit_slurm_squeue(cs)
    _warm_launcher(cs)


def _joblib_two_jobs(cs: ConfigStore) -> None:
    """``hydra/launcher=joblib`` runs 2 jobs at a time unless ``hydra.launcher.n_jobs`` says
    otherwise (the plugin's own default, -1, takes every CPU). Replaces the plugin's entry.
    Hydra's one-time plugin scan re-executes each plugin's config module (which stores the
    plugin's own default), so the scan is triggered first and the entry replaced after it."""
    try:
        from hydra_plugins.hydra_joblib_launcher.config import JobLibLauncherConf
    except ImportError:  # plugin not installed: hydra/launcher=joblib is unavailable anyway
        return
    from hydra.core.plugins import Plugins

    Plugins.instance()  # the scan (once per process)
    cs.store(group="hydra/launcher", name="joblib", node=JobLibLauncherConf(n_jobs=2),
             provider="joblib_launcher")


def _submitit_slurm_squeue(cs: ConfigStore) -> None:
    """``hydra/launcher=submitit_slurm`` is vmsctl's ``vmsctl_slurm``
    (``hydra_plugins/vmsctl_launcher``): the plugin's keys plus ``poll``, run by
    ``hydra_plugins.vmsctl_launcher.slurm_launcher.SlurmLauncher`` (polls with squeue where
    the cluster has no accounting; a job Slurm killed is recorded as failed). Replaces the
    plugin's entry after the scan, as :func:`_joblib_two_jobs` does."""
    try:
        from hydra_plugins.vmsctl_launcher import VmsctlSlurmQueueConf
    except ImportError:  # hydra-submitit-launcher not installed
        return
    from hydra.core.plugins import Plugins

    Plugins.instance()
    cs.store(group="hydra/launcher", name="submitit_slurm", node=VmsctlSlurmQueueConf(),
             provider="vmsctl")


def _warm_launcher(cs: ConfigStore) -> None:
    """``hydra/launcher=warm`` (``hydra_plugins/vmsctl_launcher/warm_launcher.py``) with the
    harness's warm-up (:func:`benchmarks.sweep.warm.load_compiled`) and its record of a job whose
    worker died (:func:`benchmarks.run.record_failed_job`). Replaces the plugin's entry after
    the scan, as :func:`_joblib_two_jobs` does."""
    try:
        from hydra_plugins.vmsctl_launcher.warm_conf import WarmLauncherConf
    except ImportError:  # pragma: no cover - the plugin folder is not on the path
        return
    from hydra.core.plugins import Plugins

    Plugins.instance()
    cs.store(group="hydra/launcher", name="warm", provider="vmsctl",
             node=WarmLauncherConf(warm_up="benchmarks.sweep.warm:load_compiled",
                                   record_failed="benchmarks.run:record_failed_job"))


register_configs()
