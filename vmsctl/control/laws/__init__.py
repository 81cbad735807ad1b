"""The control laws: the law base and its registry (:mod:`.base`: :class:`LawInputs`,
:class:`HierarchicalLaw`, :data:`LAWS`, :func:`register_law`), Table 1's four laws
(:mod:`.table1`) and the baselines beyond Table 1 (:mod:`.baselines`: sta, gsta, osc,
osc_successive, tpik). Importing this package registers them all, so every importer of the
registry (validation, the harness, parallel launchers' workers) sees them; the compiled laws
are a table of :mod:`vmsctl.control.controller`.
"""

from __future__ import annotations

from vmsctl.control.laws.base import LAWS, HierarchicalLaw, LawInputs, make_law, register_law, sat
from vmsctl.control.laws.table1 import CSMALaw, HydrodynamicLaw, SlidingModeLaw, StandardLaw

__all__ = ["LawInputs", "HierarchicalLaw", "StandardLaw", "HydrodynamicLaw", "SlidingModeLaw",
           "CSMALaw", "LAWS", "sat", "make_law", "register_law"]

# the baselines register after Table 1's laws (the registry's order)
from vmsctl.control.laws import baselines  # noqa: E402,F401
