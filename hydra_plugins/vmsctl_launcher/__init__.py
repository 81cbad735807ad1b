"""vmsctl's Hydra launcher configs (found by Hydra's plugin discovery in ``hydra_plugins.*``).

``hydra/launcher=vmsctl_slurm``: hydra-submitit-launcher's ``submitit_slurm`` config with the
launcher :class:`.slurm_launcher.SlurmLauncher` (polls with ``squeue`` where the cluster has
no accounting; a job Slurm killed is recorded as failed) and one more key, ``poll``.
``benchmarks/__init__.py`` stores it as ``hydra/launcher=submitit_slurm`` too.
Only the config lives here: plugin discovery imports this module at every start, the launcher
(and submitit) are imported when a sweep launches.
"""

from dataclasses import dataclass

from hydra.core.config_store import ConfigStore
from hydra_plugins.hydra_submitit_launcher.config import SlurmQueueConf


@dataclass
class VmsctlSlurmQueueConf(SlurmQueueConf):
    """hydra-submitit-launcher's Slurm config plus ``poll``."""

    _target_: str = "hydra_plugins.vmsctl_launcher.slurm_launcher.SlurmLauncher"
    # how job states are polled: auto (squeue where accounting is off, else sacct), squeue, sacct
    poll: str = "auto"


ConfigStore.instance().store(group="hydra/launcher", name="vmsctl_slurm",
                             node=VmsctlSlurmQueueConf(), provider="vmsctl")
