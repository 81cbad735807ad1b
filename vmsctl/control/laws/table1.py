"""The four control laws of Table 1, (12), (13), (14) and (16), in the common form of
:class:`~vmsctl.control.laws.base.HierarchicalLaw`; importing this module registers them (in
this order) in :data:`~vmsctl.control.laws.base.LAWS`.
"""

from __future__ import annotations

import numpy as np

from vmsctl.control.laws.base import HierarchicalLaw, register_law, sat

__all__ = ["StandardLaw", "HydrodynamicLaw", "SlidingModeLaw", "CSMALaw"]


class StandardLaw(HierarchicalLaw):
    """(12): tau = g + Jbar^T (Lambda vr_dot + Gamma_d v_r + Gamma_s v - K_d s).

    Garofalo and Ott (2020) extended to VMS.
    """

    name, equation, hydrodynamic = "standard", "(12)", False


class HydrodynamicLaw(HierarchicalLaw):
    """(13): (12) plus compensation of the known (linear) damping, Delta_d v_r + Delta_nd v."""

    name, equation = "hydrodynamic", "(13)"


class SlidingModeLaw(HierarchicalLaw):
    """(14): (13) minus K_s sgn(s), the first-order sliding-mode term."""

    name, equation = "smc", "(14)"

    def sliding_term(self, s):
        return np.sign(s)


class CSMALaw(HierarchicalLaw):
    """(16): (13) minus K_s sat_eps(s) with sat_eps of (15), the continuous approximation."""

    name, equation = "csma", "(16)"

    def sliding_term(self, s):
        return sat(s, self.eps)


for _law in (StandardLaw, HydrodynamicLaw, SlidingModeLaw, CSMALaw):
    register_law(_law)
