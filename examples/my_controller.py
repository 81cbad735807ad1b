"""Add your own control law to the harness: a runnable example.

    python examples/my_controller.py scenario=short            # the law below, CSMA's gains
    python examples/my_controller.py -m controller.name=tanh_smc,csma scenario=short

The law: (13) minus K_s tanh(s / eps), a smooth boundary layer in place of CSMA's sat_eps (15).
Every law of Table 1 shares one form (vmsctl/control/laws/); a new one subclasses
:class:`vmsctl.control.laws.HierarchicalLaw`, overrides :meth:`sliding_term` (or ``task_force`` /
``torque`` for more) and is registered with :func:`vmsctl.control.laws.register_law` under the name
that
``controller.name`` selects. The config is the harness's own (``conf/``): all overrides work,
and the gains come from ``controller=...`` (default: csma's, K'_p = K'_d = 3, K'_s = 5).
Unless ``controller.name=...`` is given, this script selects ``tanh_smc``. Outputs go where
``python -m benchmarks.run`` puts them (``outputs/...``, ``multirun/...``).
"""

from __future__ import annotations

import sys

import hydra
import numpy as np
from omegaconf import DictConfig

from benchmarks.run import cli, run_job
from vmsctl.control.laws import HierarchicalLaw, register_law


class TanhSlidingLaw(HierarchicalLaw):
    """(13) minus K_s tanh(s / eps): a smooth approximation of sgn(s) in (14)."""

    name = "tanh_smc"
    equation = "(13) - K_s tanh(s/eps)"
    hydrodynamic = True  # compensate the known (linear) damping, as (13)-(16) do

    def sliding_term(self, s: np.ndarray) -> np.ndarray:
        return np.tanh(np.asarray(s) / self.eps)


def register() -> None:
    """Make ``controller.name=tanh_smc`` available (idempotent; also in launcher workers,
    which receive this script's functions by value and call this again in ``main``)."""
    register_law(TanhSlidingLaw)


register()


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    register()  # a joblib/submitit worker may not have imported this module as __main__
    run_job(cfg)


if __name__ == "__main__":
    if not any(a.split("=", 1)[0].lstrip("+") == "controller.name" for a in sys.argv[1:]):
        sys.argv.append(f"controller.name={TanhSlidingLaw.name}")
    cli(main)  # Hydra's composition errors as one line, exit code 2
