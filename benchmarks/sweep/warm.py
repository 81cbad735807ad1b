"""What a warm worker of ``hydra/launcher=warm`` does once at its start
(``hydra_plugins/vmsctl_launcher/warm_launcher.py``; the worker has imported the task's
module, ``benchmarks.run``, before): :func:`load_compiled`."""

from __future__ import annotations

__all__ = ["load_compiled"]


def load_compiled() -> None:
    """Load the compiled path from numba's cache (and the modules a run imports): a 10 ms run
    of the default experiment (the paper's CSMA job on the AIAUV, compiled callback), quiet,
    no files. Every plant and law of the harness runs the same compiled functions (numba
    compiles per argument type, not per array shape), so no job of the sweep loads them
    again."""
    from vmsctl.config import ExperimentConf
    from vmsctl.sim.experiment import Experiment

    conf = ExperimentConf()
    conf.quiet = True
    conf.sim.progress_every = 0.0
    conf.scenario.duration = 0.01
    conf.scenario.transient = 0.0
    Experiment(conf).run()
