"""What the plant applies that the controller's model does not know, listed and watched.

The controller's model (:mod:`vmsctl.plants.dynamics`, docs/known-model.md) holds every force MuJoCo
applies that is linear and known: M (rigid body, armature), C, g = gravity - buoyancy
(``gravcomp``) + the joint springs (``jnt_stiffness`` about ``qpos_spring``) and the linear
D = the fluid's Stokes term + ``dof_damping``. Everything else MuJoCo may apply is *unmodelled*:

- :func:`unmodelled_terms` lists, from the plant's MjModel, each unmodelled term the plant
  has (``metrics.json["unmodelled"]`` of every run), one line each, ``"<term>: <detail>"``;
- :class:`UnmodelledMonitor` watches a run at the recorder's sample points (every
  ``sim.record_every`` steps) for the constraint forces MuJoCo adds when they act (a contact,
  an engaged joint limit, friction loss on a moving joint, an equality constraint: rows of
  ``efc_force`` != 0) and gives one ``unmodelled: ...`` warning per kind that acted, plus one
  for each term that acts throughout the run and is not the paper's own premise.

The fluid's nonlinear part (``opt.density`` > 0: quadratic drag, and with the ellipsoid model
lift and added-mass forces) is listed but not warned about: the paper's controller knows only
the linear damping by design (Dyrhaug et al. 2023, Section 6), so a warning would be on every
run of the paper's own conditions.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["unmodelled_terms", "UnmodelledMonitor"]

_DSBL = mujoco.mjtDisableBit
_C = mujoco.mjtConstraint
#: constraint rows of ``efc_type`` -> the term they belong to
_EFC_TERMS = {
    int(_C.mjCNSTR_EQUALITY): "equality constraint",
    int(_C.mjCNSTR_FRICTION_DOF): "frictionloss",
    int(_C.mjCNSTR_FRICTION_TENDON): "tendon frictionloss",
    int(_C.mjCNSTR_LIMIT_JOINT): "joint limit",
    int(_C.mjCNSTR_LIMIT_TENDON): "tendon limit",
    int(_C.mjCNSTR_CONTACT_FRICTIONLESS): "contact",
    int(_C.mjCNSTR_CONTACT_PYRAMIDAL): "contact",
    int(_C.mjCNSTR_CONTACT_ELLIPTIC): "contact",
}
_OBJ = {"frictionloss": mujoco.mjtObj.mjOBJ_DOF, "joint limit": mujoco.mjtObj.mjOBJ_JOINT,
        "tendon frictionloss": mujoco.mjtObj.mjOBJ_TENDON,
        "tendon limit": mujoco.mjtObj.mjOBJ_TENDON,
        "equality constraint": mujoco.mjtObj.mjOBJ_EQUALITY}
#: terms that, where present, act throughout a run (warned about once); the fluid's nonlinear
#: part is not among them (the paper's premise, see the module docstring)
_STANDING = ("polynomial stiffness", "polynomial damping", "plastic springs",
             "tendon spring-dampers", "actuator bias", "wind", "flex", "plugins",
             "passive callback", "implicit damping")


def _off(model: mujoco.MjModel, bit) -> bool:
    return bool(model.opt.disableflags & bit)


def _names(model: mujoco.MjModel, obj, ids) -> list[str]:
    return [mujoco.mj_id2name(model, obj, int(i)) or f"#{int(i)}" for i in ids]


def _dof_names(model: mujoco.MjModel, dofs) -> list[str]:
    """A dof by its joint's name (with the dof's index in a multi-dof joint)."""
    out = []
    for v in dofs:
        j = int(model.dof_jntid[v])
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
        k = int(v) - int(model.jnt_dofadr[j])
        single = int(model.jnt_type[j]) >= int(mujoco.mjtJoint.mjJNT_SLIDE)  # slide, hinge
        out.append(name if single else f"{name}[{k}]")
    return out


def _can_collide(model: mujoco.MjModel) -> bool:
    """Whether any two geoms of different bodies have compatible contype/conaffinity, or an
    explicit ``<pair>`` exists (MuJoCo's filters beyond that are not applied: 'may')."""
    if model.npair:
        return True
    ct, ca, body = model.geom_contype, model.geom_conaffinity, model.geom_bodyid
    compat = ((ct[:, None] & ca[None, :]) | (ca[:, None] & ct[None, :])) != 0
    return bool((compat & (body[:, None] != body[None, :])).any())


def _fluid_terms(model: mujoco.MjModel) -> list[str]:
    o, out = model.opt, []
    if o.density > 0:
        out.append(f"fluid (nonlinear): opt.density={o.density:g}, MuJoCo's quadratic drag "
                   "(and, on fluid-ellipsoid geoms, lift and added-mass forces); the "
                   "controller knows only the Stokes term")
    if (o.density > 0 or o.viscosity > 0) and np.any(o.wind):
        out.append(f"wind: the fluid moves at opt.wind={list(map(float, o.wind))}; the "
                   "controller's D acts on the absolute velocity")
    return out


def _constraint_terms(model: mujoco.MjModel) -> list[str]:
    out = []
    if _off(model, _DSBL.mjDSBL_CONSTRAINT):
        return out
    if not _off(model, _DSBL.mjDSBL_CONTACT) and _can_collide(model):
        out.append("contact: geoms may collide (contacts are on); contact forces")
    lim = np.flatnonzero(model.jnt_limited)
    if len(lim) and not _off(model, _DSBL.mjDSBL_LIMIT):
        out.append(f"joint limit: jnt_range on {_names(model, mujoco.mjtObj.mjOBJ_JOINT, lim)} "
                   "(a constraint force when a limit is engaged)")
    fr = np.flatnonzero(model.dof_frictionloss > 0)
    if len(fr) and not _off(model, _DSBL.mjDSBL_FRICTIONLOSS):
        out.append(f"frictionloss: dof_frictionloss > 0 on {_dof_names(model, fr)} (dry "
                   "friction, a constraint force while the joint moves or is pushed)")
    if model.neq and model.eq_active0.any() and not _off(model, _DSBL.mjDSBL_EQUALITY):
        out.append(f"equality constraint: {int(model.eq_active0.sum())} active")
    if model.ntendon and (model.tendon_limited.any() or (model.tendon_frictionloss > 0).any()):
        out.append("tendon limit / frictionloss: tendon constraints")
    return out


def _passive_terms(model: mujoco.MjModel, integrator: str) -> list[str]:
    out = []
    springs_on = not _off(model, _DSBL.mjDSBL_SPRING)
    dampers_on = not _off(model, _DSBL.mjDSBL_DAMPER)
    if springs_on and np.any(model.jnt_stiffnesspoly):
        out.append("polynomial stiffness: jnt_stiffnesspoly != 0 (the higher-order spring terms)")
    if dampers_on and np.any(model.dof_dampingpoly):
        out.append("polynomial damping: dof_dampingpoly != 0 (the higher-order damper terms)")
    if springs_on and np.any(model.jnt_springyield > 0):
        out.append("plastic springs: jnt_springyield > 0 (the spring reference moves)")
    if model.ntendon and (np.any(model.tendon_stiffness) or np.any(model.tendon_damping)):
        out.append("tendon spring-dampers: tendon_stiffness / tendon_damping != 0")
    if np.any(model.actuator_biasprm) or np.any(model.actuator_damping):
        out.append("actuator bias: actuator_biasprm / actuator_damping != 0 (forces the "
                   "allocation's B u does not hold)")
    if model.nflex:
        out.append(f"flex: {model.nflex} flexible bodies")
    if model.nplugin:
        out.append(f"plugins: {model.nplugin} plugin instances (their forces)")
    if mujoco.get_mjcb_passive() is not None:
        out.append("passive callback: mjcb_passive is installed (its forces)")
    implicit = (integrator in ("implicit", "implicitfast")
                or (integrator == "Euler" and not _off(model, _DSBL.mjDSBL_EULERDAMP)))
    if implicit and dampers_on and np.any(model.dof_damping):
        out.append(f"implicit damping: sim.integrator={integrator} integrates dof_damping "
                   "implicitly (the plant's damping acts on the step's end velocity, O(dt) "
                   "from D zeta; RK4 applies it as modelled)")
    return out


def unmodelled_terms(model: mujoco.MjModel, integrator: str = "RK4") -> list[str]:
    """Each force the plant ``model`` may apply that the controller's model does not hold,
    one line ``"<term>: <detail>"`` (see the module docstring); [] for none."""
    return _fluid_terms(model) + _constraint_terms(model) + _passive_terms(model, integrator)


class UnmodelledMonitor:
    """Watches a run for unmodelled forces that act (see the module docstring).

    :meth:`sample` at the recorder's sample points (a few microseconds when no constraint
    row is active); :meth:`metrics` and :meth:`warnings` at the end; :meth:`saved` /
    :meth:`restore` for the chunked loop's replay."""

    def __init__(self, model: mujoco.MjModel, integrator: str = "RK4"):
        self.model = model
        self.terms = unmodelled_terms(model, integrator)
        self.standing = [t for t in self.terms if t.split(":", 1)[0] in _STANDING]
        self.samples = 0
        self.acting: dict[str, dict] = {}

    def sample(self, t: float, d: mujoco.MjData) -> None:
        """Note each constraint kind whose force is nonzero in ``d`` (its last mj_forward)."""
        self.samples += 1
        n = d.nefc
        if n == 0:
            return
        force = d.efc_force[:n]
        on = np.flatnonzero(force != 0.0)
        if not len(on):
            return
        types, ids = d.efc_type[:n], d.efc_id[:n]
        seen: set[str] = set()
        for r in on.tolist():
            term = _EFC_TERMS.get(int(types[r]), "constraint")
            a = self.acting.setdefault(term, {"t0": float(t), "n": 0, "max": 0.0, "ids": set()})
            a["max"] = max(a["max"], abs(float(force[r])))
            if term in _OBJ:
                a["ids"].add(int(ids[r]))
            if term not in seen:
                seen.add(term)
                a["n"] += 1

    def saved(self):
        return self.samples, {k: {**v, "ids": set(v["ids"])} for k, v in self.acting.items()}

    def restore(self, saved) -> None:
        self.samples, acting = saved
        self.acting = {k: {**v, "ids": set(v["ids"])} for k, v in acting.items()}

    def _who(self, term: str, ids) -> str:
        if term not in _OBJ or not ids:
            return ""
        m = self.model
        names = (_dof_names(m, sorted(ids)) if term == "frictionloss"
                 else _names(m, _OBJ[term], sorted(ids)))
        return f" on {names}"

    def metrics(self) -> dict:
        """``unmodelled`` (the plant's unmodelled terms) and ``unmodelled_acting`` (the
        constraint kinds that acted at a sample point, in the order first seen)."""
        return {"unmodelled": list(self.terms), "unmodelled_acting": list(self.acting)}

    def warnings(self) -> list[str]:
        """One ``unmodelled: ...`` line per constraint kind that acted, and one per standing
        term (a term of :data:`_STANDING` the plant has)."""
        w = []
        for term, a in self.acting.items():
            frac = a["n"] / max(self.samples, 1)
            w.append(f"unmodelled: {term}{self._who(term, a['ids'])} acted at {a['n']} of "
                     f"{self.samples} samples ({100 * frac:.0f} %) from t={a['t0']:.3f} s, "
                     f"max |force| {a['max']:.3g}; the controller's model does not hold it")
        for t in self.standing:
            w.append(f"unmodelled: {t} (acts throughout the run)")
        return w

