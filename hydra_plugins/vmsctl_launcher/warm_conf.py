"""The config of ``hydra/launcher=warm`` (:mod:`.warm_launcher`), stored in Hydra's ConfigStore
under ``hydra/launcher``. Hydra's plugin scan imports this module at every start; the launcher
module is imported when a sweep launches. (No ``from __future__ import annotations``: the
scan runs the module outside ``sys.modules``, where a dataclass cannot resolve string
annotations.)"""

from dataclasses import dataclass
from typing import Optional

from hydra.core.config_store import ConfigStore


@dataclass
class WarmLauncherConf:
    """``hydra/launcher=warm``: ``n_jobs`` warm workers (-1: one per CPU); ``warm_up``: a
    ``module:function`` each worker calls once at its start; ``record_failed``: a
    ``module:function(out_dir, container, message, overrides)`` that records a job whose
    worker died (then the job counts as completed with that record, as a failed job of the
    harness does)."""

    _target_: str = "hydra_plugins.vmsctl_launcher.warm_launcher.WarmLauncher"
    n_jobs: int = 2
    warm_up: Optional[str] = None  # noqa: UP045 - OmegaConf reads it
    record_failed: Optional[str] = None  # noqa: UP045


ConfigStore.instance().store(group="hydra/launcher", name="warm", node=WarmLauncherConf(),
                             provider="vmsctl")
