"""A plant report a user can act on: ``python -m benchmarks.doctor [overrides]``.

Composes the same config as ``benchmarks.run`` (any override, e.g. ``plant.mjcf=FILE
plant.keyframe=null plant.ee_site=tool``), builds the experiment (every check of a run: a
model lacking a part, a bad key or value gives ONE line ``vmsctl: error: ...`` and exit 2) and
prints, without running the closed loop:

- the model: DoF, free joint, hinge joints and their ranges, the start (keyframe or qpos0);
- the actuators and their limits (thrusters: site transmission; motors: joint transmission);
- rank and condition number of B(q) at the start (all actuators, and the thrusters on the base);
- weight versus buoyancy (``gravcomp``) and what it costs the thrusters;
- the damping the controller will know (the linear Stokes part of MuJoCo's fluid model and
  ``dof_damping``), what it will not (vmsctl.plants.known_model), and
  whether the plant has more (quadratic drag, unknown to the paper's controller);
- MuJoCo warnings and the base drift after 1 s of zero control;
- each DoF's authority (:mod:`vmsctl.plants.authority`: the largest force / moment the actuators
  produce along it alone, an LP) against the disturbance's level f_i there, flagging every
  f_i / authority_i above :data:`AUTHORITY_FLAG` (no law can be expected to reject it);
- per task of the stack: its rank at the start, the eigenvalues of Lambda_i, the fastest
  closed-loop rate (K'_d + K'_s / eps) / lambda_min(Lambda_i) against what 1 ms RK4 resolves,
  and the sliding-condition margin K'_s - max_k |(Jbar_i^+T f)_k| of the paper's proof
  (negative: SMC/CSMA cannot hold that task against the disturbance f at these gains);
- the gains the ``lambda_rate`` procedure (:func:`lambda_rate_gains`) gives this plant;
- a list of findings, each with what to do.

Exit code 0 when the report was made (whatever it found), 2 for invalid input.

The sliding margin here is :func:`vmsctl.sim.diagnostics.sliding_margin` (the definition the run's
``sliding_margin_<task>`` metrics use) at the start state only; the run records its minimum
over the whole run.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import mujoco
import numpy as np

__all__ = ["main", "sliding_margins", "lambda_rate_gains", "closed_loop_rate", "report",
           "REF_LAMBDA", "PAPER_GAINS", "RK4_LIMIT", "AUTHORITY_FLAG", "dof_labels",
           "authority_rows"]

#: geometric mean of the eigenvalues of the AIAUV's end-effector Lambda at ``c_shape`` (kg, the
#: controller's 1.4 M of the paper's model error): the mass scale the paper's gains were tuned on
REF_LAMBDA = 2.81
#: the paper's gains (Section 6) per law: (K'_p, K'_d, K'_s)
PAPER_GAINS = {"standard": (1.2, 200.0, 0.0), "hydrodynamic": (1.2, 200.0, 0.0),
               "smc": (3.0, 3.0, 5.0), "csma": (3.0, 3.0, 5.0)}
#: h * |lambda| below which classical RK4 is stable on a linear decay (2.785)
RK4_LIMIT = 2.785
#: f_i / authority_i above which the doctor flags a DoF (issue 26: a scenario is not degenerate
#: when every component stays at or below half the plant's authority)
AUTHORITY_FLAG = 0.5
#: where ``python -m benchmarks.plant_gains`` records its verdicts (one JSON file per plant)
PLANT_GAINS_DIR = Path(__file__).resolve().parent / "plant_gains"



def recorded_verdict(plant: str, law: str, out_dir: Path = PLANT_GAINS_DIR) -> str | None:
    """The verdict the procedure recorded for ``law`` on ``plant``
    (``benchmarks/plant_gains/<plant>.json``), or None where there is no record."""
    try:
        rec = json.loads((Path(out_dir) / f"{plant}.json").read_text())
        return str(rec["laws"][law]["verdict"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _task_blocks(dec) -> list[slice]:
    return list(dec.slices)


def _gain_vector(K, sl: slice) -> np.ndarray:
    """The diagonal of a block gain matrix (block_gain's output) on one task."""
    return np.diag(np.asarray(K)[sl, sl]).copy()


def disturbance_qfrc(exp, t: float = 0.0) -> np.ndarray:
    """The disturbance f at time t as MuJoCo's generalised force (what the plant gets)."""
    d = mujoco.MjData(exp.model)
    d.qpos[:] = exp.data.qpos
    d.qvel[:] = exp.data.qvel
    mujoco.mj_forward(exp.model, d)
    d.qfrc_applied[:] = 0.0
    exp.disturbance.apply(d, t)
    return np.array(d.qfrc_applied)


def sliding_margins(exp, x, dec, f: np.ndarray) -> list[dict]:
    """Per task: K'_s - max_k |(Jbar_i^+T f)_k| (the sliding condition of the paper's proof,
    element-wise like sgn(s)), with the rank and Lambda's eigenvalues at the same state."""
    from vmsctl.sim.diagnostics import sliding_margin

    ctl = exp.controller
    margins = sliding_margin(dec, ctl.Ks, f)  # the run recorder's definition (issue 18)
    out = []
    for i, sl in enumerate(_task_blocks(dec)):
        task = exp.stack.tasks[i]
        rank = int(dec.ranks[i])
        Jf = dec.Jbar_pinv[:, sl].T @ f
        ks = _gain_vector(ctl.Ks, sl)
        lam = np.linalg.eigvalsh(0.5 * (x.Lambda[sl, sl] + x.Lambda[sl, sl].T))
        nz = lam[lam > 1e-9 * max(1.0, float(np.max(np.abs(lam))))]
        out.append({
            "task": task.name, "dim": sl.stop - sl.start, "rank": rank,
            "lambda_min": float(nz.min()) if nz.size else float("nan"),
            "lambda_max": float(nz.max()) if nz.size else float("nan"),
            "disturbance": float(np.max(np.abs(Jf))) if rank else 0.0,
            "Jf": np.abs(Jf) if rank else np.zeros(sl.stop - sl.start),  # |(Jbar_i^+T f)_k|
            "margin": float(margins[i]) if rank else float("nan"),
            "kd": _gain_vector(ctl.Kd, sl), "ks": ks,
            "Lambda": x.Lambda[sl, sl].copy(), "Kd": np.asarray(ctl.Kd)[sl, sl].copy(),
            "Ks": np.asarray(ctl.Ks)[sl, sl].copy(),
        })
    return out


def closed_loop_rate(Lam: np.ndarray, K: np.ndarray) -> float:
    """The fastest rate of Lambda s_dot = -K s on the task's active subspace: the largest
    |eigenvalue| of Lambda^+ K (1/s). ``K``: the projected K_d (+ K_s / eps for the sliding
    laws, the slope of sat_eps near s = 0)."""
    ev = np.linalg.eigvals(np.linalg.pinv(Lam, rcond=1e-9) @ K)
    return float(np.max(np.abs(ev))) if ev.size else float("nan")


def lambda_rate_gains(exp, x, law: str, ref_lambda: float = REF_LAMBDA) -> dict:
    """The ``lambda_rate`` procedure: the paper's gains with the paper's closed-loop rates.

    The paper tuned (K'_p, K'_d, K'_s) on its vehicle; its rates are K'_d / Lambda and
    (K'_d + K'_s / eps) / Lambda. Here K'_p is kept (a rate itself, 1/s), and K'_d, K'_s become
    one vector per task, direction k scaled by Lambda_i[k, k] / ``ref_lambda`` (the AIAUV's
    end-effector mass scale, :data:`REF_LAMBDA`), so each direction of each task gets the rate
    the paper's gains give on the AIAUV and the inputs scale with the plant's inertia. Lambda
    is the controller's (model error included) at the start state; a task inactive there
    (Jbar_i = 0) takes the diagonal of M on the joint it controls (or the mean of M's
    diagonal), so its gains stay positive. Rounded to 3 significant digits.
    """
    kp, kd, ks = PAPER_GAINS[law]
    dec_dims = exp.stack.dims
    offs = np.cumsum([0, *dec_dims])
    M = exp.controller.view.mass(exp.data) * exp.controller.model_error.inertia_scale
    Mdiag = np.diag(M)
    kd_l, ks_l = [], []
    for i, task in enumerate(exp.stack.tasks):
        sl = slice(offs[i], offs[i + 1])
        lam = np.diag(x.Lambda[sl, sl]).copy()
        if not np.any(lam > 1e-12):
            dof = getattr(task, "dof", None)
            lam = np.full(sl.stop - sl.start,
                          Mdiag[dof] if dof is not None else float(np.mean(Mdiag)))
        scale = lam / ref_lambda

        def r3(v):
            return [float(f"{a:.3g}") for a in v]

        kd_l.append(r3(kd * scale) if len(scale) > 1 else r3(kd * scale)[0])
        ks_l.append(r3(ks * scale) if len(scale) > 1 else r3(ks * scale)[0])
    return {"kp": kp, "kd": kd_l, "ks": ks_l}


def dof_labels(plant) -> list[str]:
    """The DoF names in the paper's coordinates: base surge ... yaw, then the joints."""
    return ["base x", "base y", "base z", "base roll", "base pitch", "base yaw",
            *plant.names["joints"]]


def authority_rows(exp) -> list[dict]:
    """Per DoF: authority (+, -, min; :func:`vmsctl.plants.authority.dof_authority` at the start),
    the disturbance's level f_i (paper coordinates; 0 for a kind without one) and
    |f_i| / authority_i (inf where the authority is 0 and f_i is not)."""
    from vmsctl.plants.authority import dof_authority

    a, plus, minus = dof_authority(exp.plant, exp.data, both=True)
    f = np.asarray(getattr(exp.disturbance, "f", np.zeros(exp.plant.nv)), dtype=float)
    rows = []
    for i, label in enumerate(dof_labels(exp.plant)):
        fi = abs(float(f[i]))
        r = fi / a[i] if a[i] > 0 else (math.inf if fi > 0 else 0.0)
        rows.append({"dof": label, "plus": float(plus[i]), "minus": float(minus[i]),
                     "authority": float(a[i]), "f": float(f[i]), "ratio": float(r),
                     "flag": bool(r > AUTHORITY_FLAG)})
    return rows


def _authority_report(exp, w, todo) -> None:
    """The doctor's authority table and its findings."""
    from vmsctl.errors import ConfigError

    c = exp.cfg.disturbance
    try:
        rows = authority_rows(exp)
    except ConfigError as exc:
        w(f"authority per DoF: not defined ({exc})")
        return
    w(f"authority per DoF (vmsctl.plants.authority: largest force / moment along it alone within "
      f"the limits, LP; min of + and -) vs the disturbance {c.name!r} (scale {c.scale!r}"
      f"{f', ratio {c.ratio}' if c.scale == 'authority' else ''}):")
    w("  DoF                 +auth      -auth  authority          f  f/authority")
    for r in rows:
        w(f"  {r['dof']:<14} {r['plus']:10.4g} {r['minus']:10.4g} {r['authority']:10.4g} "
          f"{r['f']:10.4g}  {r['ratio']:10.3g}{'  > 0.5 !' if r['flag'] else ''}")
        if r["flag"]:
            todo.append(f"the disturbance on {r['dof']} ({r['f']:.3g}) is {r['ratio']:.3g} of "
                        f"its authority {r['authority']:.3g} (> {AUTHORITY_FLAG:g}): no law can "
                        "be expected to reject it; size it to the plant with "
                        "disturbance.scale=authority (disturbance.ratio, default 0.1)")


def _zero_control_check(exp, seconds: float = 1.0) -> tuple[dict, np.ndarray, np.ndarray]:
    """MuJoCo warnings and the base displacement / rotation after ``seconds`` of zero control
    (a copy of the model and data; no controller, no disturbance)."""
    m = exp.model
    d = mujoco.MjData(m)
    d.qpos[:] = exp.data.qpos
    d.qvel[:] = 0.0
    d.ctrl[:] = 0.0
    mujoco.mj_forward(m, d)
    prev = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(None)
    try:
        p0 = d.qpos[:3].copy()
        for _ in range(int(round(seconds / m.opt.timestep))):
            mujoco.mj_step(m, d)
            if not np.all(np.isfinite(d.qpos)):
                break
    finally:
        mujoco.set_mjcb_control(prev)
    warns = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(d.warning)
             if w.number}
    return warns, d.qpos[:3] - p0, d.qvel[:6].copy()


def _fmt_range(lo: float, hi: float) -> str:
    return f"[{lo:g}, {hi:g}]" if math.isfinite(lo) or math.isfinite(hi) else "unlimited"


def report(exp) -> tuple[str, list[str]]:
    """The report's text and its findings (each a line saying what to do)."""
    c = exp.cfg
    plant, m, d = exp.plant, exp.model, exp.data
    lines: list[str] = []
    todo: list[str] = []
    w = lines.append
    name = lambda obj, i: mujoco.mj_id2name(m, obj, int(i)) or f"#{i}"  # noqa: E731
    w(f"plant {c.plant.name}: {plant.path}")
    w(f"  DoF d = nv = {m.nv} (6 free + {plant.n_joints} hinge), nq = {m.nq}, nu = {m.nu}")
    w(f"  free joint {name(mujoco.mjtObj.mjOBJ_JOINT, plant.free_joint)!r} on body "
      f"{name(mujoco.mjtObj.mjOBJ_BODY, plant.base_body)!r}; sites ee="
      f"{c.plant.ee_site!r}, base={c.plant.base_site!r}")
    if plant.keyframe is not None:
        w(f"  start: keyframe {c.plant.keyframe!r}")
    else:
        w("  start: the model's qpos0 (plant.keyframe=null)")
    for j in plant.hinge_joints:
        lim = m.jnt_limited[j]
        rng = m.jnt_range[j] if lim else (-np.inf, np.inf)
        q = float(d.qpos[m.jnt_qposadr[j]])
        w(f"  joint {name(mujoco.mjtObj.mjOBJ_JOINT, j)}: axis {np.round(m.jnt_axis[j], 3)},"
          f" range {_fmt_range(*rng)} rad, start {q:.4g}")
        if lim and not rng[0] <= q <= rng[1]:
            todo.append(f"joint {name(mujoco.mjtObj.mjOBJ_JOINT, j)} starts at {q:.4g} outside "
                        f"its range: choose a keyframe inside the range")
    lo, hi = plant.ctrl_limits()
    w(f"actuators: {len(plant.thrusters)} thrusters (site transmission), {len(plant.motors)}"
      " joint motors (joint transmission)")
    for a in [*plant.thrusters, *plant.motors]:
        w(f"  {name(mujoco.mjtObj.mjOBJ_ACTUATOR, a)}: limits {_fmt_range(lo[a], hi[a])}"
          f"{'  (asymmetric)' if math.isfinite(lo[a]) and abs(lo[a] + hi[a]) > 1e-12 else ''}")
    unlimited = [name(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(m.nu)
                 if not (math.isfinite(lo[a]) and math.isfinite(hi[a]))]
    if unlimited:
        todo.append(f"actuators without ctrlrange {unlimited}: add ctrlrange (and "
                    "ctrllimited) so the allocation saturates like the real actuators")
    B = plant.actuator_map(d)
    sv = np.linalg.svd(B, compute_uv=False)
    rank = int(np.sum(sv > 1e-9 * max(sv.max(), 1.0)))
    cond = sv[0] / sv[rank - 1] if rank else float("inf")
    svb = np.linalg.svd(B[:6][:, plant.thrusters], compute_uv=False) if len(plant.thrusters) \
        else np.zeros(1)
    rank_b = int(np.sum(svb > 1e-9 * max(svb.max(), 1.0)))
    w(f"B(q) at the start: rank {rank} of {m.nv}, condition number {cond:.4g} "
      f"(thrusters on the base: rank {rank_b} of 6)")
    if rank < m.nv:
        todo.append(f"B has rank {rank} < d = {m.nv}: the plant is not fully actuated at the "
                    "start (add thrusters / motors, or start in a configuration where they "
                    "span every direction, like the AIAUV's C-shape)")
    # weight and buoyancy
    gmag = float(np.linalg.norm(m.opt.gravity))
    mass = m.body_mass[1:]
    lift = float(np.sum(mass * m.body_gravcomp[1:]) * gmag)
    weight = float(np.sum(mass) * gmag)
    if gmag == 0:
        w("weight vs buoyancy: no gravity")
    else:
        w(f"weight {weight:.4g} N vs buoyancy (gravcomp) {lift:.4g} N: net "
          f"{lift - weight:+.4g} N ({'buoyant' if lift > weight else 'heavy'})")
        if abs(lift - weight) > 0.5 * len(plant.thrusters) * np.nanmin(
                np.minimum(np.abs(lo[plant.thrusters]), np.abs(hi[plant.thrusters]))):
            todo.append("net weight exceeds half the thrusters' capacity: add buoyancy")
    # damping
    x, dec, ev = exp.controller.law_inputs(d, 0.0)
    from vmsctl.plants.dynamics import linear_damping_matrix

    D = linear_damping_matrix(m, d)
    w(f"damping the controller knows (linear: Stokes at viscosity {m.opt.viscosity:g} Pa s, "
      f"plus dof_damping): diag D = "
      f"{np.array2string(np.diag(D), precision=4, max_line_width=200)}")
    from vmsctl.plants.known_model import unmodelled_terms

    for term in unmodelled_terms(m, c.sim.integrator):  # docs/known-model.md
        w(f"  not in the controller's model: {term}")
    warns, drift, vel = _zero_control_check(exp)
    w(f"1 s of zero control: MuJoCo warnings {warns or 'none'}; base moved "
      f"{np.round(drift, 4)} m, velocity {np.round(vel, 3)}")
    if warns:
        todo.append(f"MuJoCo warnings with zero control {warns}: fix the model "
                    "(inertias, time step, limits) before any controller")
    _authority_report(exp, w, todo)
    # tasks: rank, Lambda, rates, sliding margins
    f = disturbance_qfrc(exp)
    eps = float(c.controller.eps)
    dt = float(m.opt.timestep)
    rk4 = RK4_LIMIT / dt
    w(f"task stack at the start ({c.controller.name}, gain set "
      f"{c.controller.gain_set!r}, eps {eps:g}; disturbance {c.disturbance.name!r}; "
      f"1 ms RK4 resolves rates below about {rk4:.0f} 1/s):")
    w("  task            dim rank  lambda_min  lambda_max  rate 1/s  |Jbar+T f|  margin K's-|.|")
    sliding = c.controller.name in ("smc", "csma")
    for r in sliding_margins(exp, x, dec, f):
        rate = closed_loop_rate(r["Lambda"], r["Kd"] + (r["Ks"] / eps if sliding else 0.0)) \
            if r["rank"] else float("nan")
        w(f"  {r['task']:<15} {r['dim']:>3} {r['rank']:>4}  {r['lambda_min']:10.4g}  "
          f"{r['lambda_max']:10.4g}  {rate:8.4g}  {r['disturbance']:10.4g}  "
          f"{r['margin']:10.4g}")
        if r["rank"] and rate > rk4:
            todo.append(f"task {r['task']}: rate {rate:.3g} 1/s > {rk4:.0f} 1/s (RK4 at this "
                        "time step cannot resolve it in the linear zone: expect chattering or "
                        "divergence): scale the gains with Lambda (the lambda_rate set below) "
                        "or shorten sim.timestep")
        if sliding and r["rank"] and r["margin"] < 0:
            todo.append(f"task {r['task']}: sliding condition violated (K'_s - |Jbar^+T f| = "
                        f"{r['margin']:.3g} < 0): SMC/CSMA cannot hold it against f; raise "
                        "K'_s there (within the rate limit) or reduce the disturbance")
    # the disturbance against the motors' limits
    for a in plant.motors:
        dof = int(m.actuator_trnid[a, 0])
        dof = int(m.jnt_dofadr[dof])
        if abs(f[dof]) > min(abs(lo[a]), abs(hi[a])):
            todo.append(f"the disturbance on {name(mujoco.mjtObj.mjOBJ_ACTUATOR, a)} "
                        f"({f[dof]:.3g} N m) exceeds its torque limit "
                        f"{min(abs(lo[a]), abs(hi[a])):g}: no law can reject it there")
    verdict = recorded_verdict(c.plant.name, c.controller.name) \
        if c.controller.gain_set == c.plant.name else None
    if verdict is not None:
        w(f"gain set {c.controller.gain_set!r} of {c.controller.name} (benchmarks.plant_gains, "
          f"benchmarks/plant_gains/{c.plant.name}.json): {verdict}")
    w("gains of the lambda_rate procedure (benchmarks.doctor.lambda_rate_gains) for this plant:")
    for law in PAPER_GAINS:
        g = lambda_rate_gains(exp, x, law)
        w(f"  {law}: kp {g['kp']}, kd {g['kd']}, ks {g['ks']}")
    if plant.keyframe is None:
        todo.append("no keyframe: the start is qpos0; add a <key> (or plant.keyframe=NAME) for "
                    "a start away from singular configurations")
    return "\n".join(lines), todo


def main(argv: list[str] | None = None) -> int:
    """Compose the config from ``argv`` overrides, build the experiment, print the report."""
    from hydra import compose, initialize_config_dir

    import benchmarks
    from benchmarks.run import build_experiment, describe_hydra_error, error_message
    from vmsctl.errors import VmsctlError
    from vmsctl.jobs import user_laws
    from vmsctl.jobs.compose import COMPOSE_ERRORS, BuildError, resolve_config

    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    from hydra.errors import MissingConfigException

    try:
        user_laws.prepare(argv)  # +controller.module=..., entry points: controller=<law>
    except VmsctlError as exc:
        print(f"vmsctl: error: {error_message(exc)}", file=sys.stderr)
        return 2
    try:
        with initialize_config_dir(str(benchmarks.CONF_DIR), version_base="1.3"):
            cfg = compose("config", overrides=[*argv, "quiet=true"])
    except (*COMPOSE_ERRORS, MissingConfigException) as exc:
        print(f"vmsctl: error: {describe_hydra_error(exc, argv)}", file=sys.stderr)
        return 2
    try:
        container = resolve_config(cfg)
        container.pop("hydra", None)
        container.pop("resume", None)
        exp = build_experiment(container)
    except (VmsctlError, BuildError) as exc:
        bad = exc.__cause__ if isinstance(exc, BuildError) else exc
        print(f"vmsctl: error: {error_message(bad)}", file=sys.stderr)
        return 2
    text, todo = report(exp)
    print(text)
    print("findings:" if todo else "findings: none")
    for t in todo:
        print(f"  - {t}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
