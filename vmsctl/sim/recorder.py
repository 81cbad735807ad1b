"""What the closed loop records besides its per-step arrays (:mod:`vmsctl.sim.loop`): the chunked
loop's time-series columns (:class:`RowColumns`), the sliding-condition margin and the
boundary-layer bandwidth (:class:`RunDiagnostics`, :mod:`vmsctl.sim.diagnostics`), and the run's
metrics from the recorded arrays (:func:`compute_metrics`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from vmsctl.control.controller import ControlOutput
from vmsctl.control.laws import CSMALaw
from vmsctl.sim.diagnostics import boundary_layer_bandwidth, task_margins

if TYPE_CHECKING:
    import mujoco

__all__ = ["compute_metrics", "boundary_layer_eps", "RowColumns", "RunDiagnostics",
           "recorded_site_tasks"]


class RowColumns:
    """The chunked loop's time series: at each recorded step the arrays :meth:`ClosedLoop._row`
    reads (x~, the ranks, s, tau, the residual and the saturation flags of the stage-1 output
    buffer; u is the loop's) copied into preallocated rows, and at the end the same columns
    computed column by column with the same operations on the same values (``math.hypot``
    and Python's ``sum`` per row), so that the series is the rows' byte for byte
    (tests/test_chunked_loop.py)."""

    _PARTS = ("s", "tau", "residual", "saturated")

    def __init__(self, loop: Any, fp, n_rows: int):  # loop: a vmsctl.sim.loop.ClosedLoop
        self.loop = loop
        sl, o = {}, 0
        for name in self._PARTS:
            n = fp.layout[name][1]
            sl[name] = slice(o, o + n)
            o += n
        self.parts = sl
        self.idx = np.concatenate([np.arange(fp.layout[p][0], fp.layout[p][0] + fp.layout[p][1])
                                   for p in self._PARTS])
        self.k = np.zeros(n_rows, dtype=np.int64)
        self.err = np.zeros((n_rows, fp.m))
        self.ranks = np.zeros((n_rows, len(fp.dims)), dtype=np.int64)
        self.out = np.zeros((n_rows, o))
        self.n = 0

    def add(self, k: int, err: np.ndarray, out_buf: np.ndarray, ranks: np.ndarray) -> None:
        j = self.n
        self.k[j] = k
        self.err[j] = err
        self.ranks[j] = ranks
        np.take(out_buf, self.idx, out=self.out[j])
        self.n = j + 1

    def columns(self, dt, u_arr, offs, rec_tasks, joint_idx, thr, mot) -> dict[str, list]:
        """name -> values, in the key order of :meth:`ClosedLoop._row`."""
        n = self.n
        ks, err, rk, out = self.k[:n], self.err[:n], self.ranks[:n], self.out[:n]
        u = u_arr[ks]
        cols: dict[str, list] = {"t": [k * dt for k in ks.tolist()]}
        for key, i, pose in rec_tasks:
            e = [err[:, offs[i] + a].tolist() for a in range(6 if pose else 3)]
            cols[f"{key}_pos_err"] = list(map(math.hypot, e[0], e[1], e[2]))
            if pose:
                cols[f"{key}_ori_err"] = list(map(math.hypot, e[3], e[4], e[5]))
        # the sums as _row's: Python's sum over the same lists (its rounding is Python's own)
        ej = np.abs(err[:, [offs[i] for i in joint_idx]]).tolist()
        rj = rk[:, joint_idx].tolist()
        pairs = [list(zip(ea, ra, strict=True)) for ea, ra in zip(ej, rj, strict=True)]
        cols["joint_active_err_l1"] = [float(sum([a for a, r in pr if r > 0])) for pr in pairs]
        cols["joint_inactive_err_l1"] = [float(sum([a for a, r in pr if r == 0])) for pr in pairs]
        cols["n_active_joint_tasks"] = [sum(r > 0 for r in ra) for ra in rj]
        cols["rank_total"] = rk.sum(axis=1).tolist()
        p = self.parts
        s, tau, res = out[:, p["s"]], out[:, p["tau"]], out[:, p["residual"]]
        sat = out[:, p["saturated"]] != 0.0
        cols["s_norm"] = [math.hypot(*r) for r in s.tolist()]
        cols["tau_norm"] = [math.hypot(*r) for r in tau.tolist()]
        cols["residual_norm"] = [math.hypot(*r) for r in res.tolist()]
        cols["n_saturated"] = sat.sum(axis=1).tolist()
        vc = self.loop.vector_columns()
        for names, arr in ((vc["s"], s), (vc["tau"], tau), (vc["sat"], sat)):
            for j, name in enumerate(names):
                cols[name] = arr[:, j].tolist()
        for key, idx in (("thrust_l1", thr), ("torque_l1", mot)):
            cols[key] = [float(sum(r)) for r in np.abs(u[:, list(idx)]).tolist()]
        pn = self.loop.exp.plant.names
        for a, name in [*zip(thr, pn["thrusters"], strict=True),
                        *zip(mot, pn["motors"], strict=True)]:
            cols[f"u_{name}"] = u[:, a].tolist()
        for i in range(rk.shape[1]):
            cols[f"rank_{i}"] = rk[:, i].tolist()
        return cols


class RunDiagnostics:
    """The sliding-condition margin (at the recorder's sample points) and the boundary-layer
    bandwidth (at the first sample) of :mod:`vmsctl.sim.diagnostics`, for laws with a sliding
    term (K'_s != 0 in a law that uses it: a K'_s given to a law without one, e.g. OSC, TPIK or
    the super-twisting laws, means nothing there); nothing for the others, so their per-step
    cost is unchanged."""

    def __init__(self, exp: Any):  # a vmsctl.sim.experiment.Experiment
        self.exp = exp
        ctl = exp.controller
        self.active = bool(np.any(ctl.Ks)) and getattr(ctl.law, "uses_ks", True)
        self.names = exp.stack.names
        self.margin = np.full(len(self.names), np.inf)
        self.margin_t = np.full(len(self.names), np.nan)
        self.bandwidth = None
        self.ks = np.diag(ctl.Ks).copy()
        self.starts = np.cumsum([0, *exp.stack.dims[:-1]]).astype(np.intp)
        self.qfrc = np.zeros(exp.model.nv)
        self.nv, self.m = exp.model.nv, exp.stack.m
        self._jb = self._jb_buf = None  # Jbar^+ of the last sample and the buffer it views
        # the boundary layer's width: CSMA's eps, or that of any law whose sliding term is a
        # boundary layer (a user law copied from csma, tanh(s/eps), ...)
        self.layer_eps = boundary_layer_eps(ctl.law) if self.active else None

    def _jbar_pinv(self, out: ControlOutput) -> np.ndarray:
        """Jbar^+ of the evaluation ``out``: a view of the fused kernel's output where it has
        one (no new decomposition: ~600 us saved per sample), else its decomposition's."""
        try:
            return out._fp.view(out._out, "Jbar_pinv", (self.nv, self.m))
        except (AttributeError, KeyError):
            return out.decomposition.Jbar_pinv

    def sample(self, t: float, d: mujoco.MjData, out: ControlOutput | None) -> None:
        if not self.active or out is None:
            return
        exp, ctl = self.exp, self.exp.controller
        if self.bandwidth is None and self.layer_eps is not None:
            self.bandwidth = boundary_layer_bandwidth(out.decomposition, ctl.Kd, ctl.Ks,
                                                      self.layer_eps)
        f = exp.disturbance.paper_force(t)
        if f is None:
            self.qfrc[:] = 0.0
        else:
            exp.plant.paper_to_qfrc(d, f, out=self.qfrc)
        buf = getattr(out, "_out", None)  # the same fixed buffer at every sample: one view
        if buf is None or buf is not self._jb_buf:
            self._jb, self._jb_buf = self._jbar_pinv(out), buf
        mg = task_margins(self._jb, self.ks, self.starts, self.qfrc)
        lower = mg < self.margin
        if lower.any():
            self.margin[lower] = mg[lower]
            self.margin_t[lower] = t

    def saved(self):
        """What :meth:`sample` changes (for a replay: vmsctl.sim.loop.ClosedLoop)."""
        return self.margin.copy(), self.margin_t.copy(), self.bandwidth

    def restore(self, saved) -> None:
        self.margin[:], self.margin_t[:], self.bandwidth = saved

    def metrics(self) -> dict:
        """``sliding_margin_<task>`` (min over the samples) and ``sliding_margin_<task>_t``
        (when), ``bandwidth_<task>`` (CSMA, at the start)."""
        out: dict = {}
        if not self.active or not np.all(np.isfinite(self.margin)):
            return out
        for i, n in enumerate(self.names):
            out[f"sliding_margin_{n}"] = float(self.margin[i])
            out[f"sliding_margin_{n}_t"] = float(self.margin_t[i])
        if self.bandwidth is not None:
            for n, b in zip(self.names, self.bandwidth, strict=True):
                out[f"bandwidth_{n}"] = float(b)
        return out


def boundary_layer_eps(law) -> float | None:
    """The width eps of the law's boundary layer, or None where its sliding term has none.

    CSMA (16): its ``eps`` (sat_eps of (15)). Any other law with a ``sliding_term``: the
    term is a boundary layer of width eps when it is odd, zero at s = 0 and linear near it
    with slope 1/eps (sat(s/eps), tanh(s/eps), ...): the slope is measured from the term
    at s = +-h and +-h/2 (h = 1e-6 eps, eps the law's own) and must agree to 1e-3; sgn(s)
    (SMC (14)) has no finite slope and no boundary layer."""
    if isinstance(law, CSMALaw):
        return float(law.eps)
    term, eps = getattr(law, "sliding_term", None), getattr(law, "eps", None)
    if term is None or not isinstance(eps, int | float) or not eps > 0:
        return None
    h = 1e-6 * float(eps)
    try:
        vals = np.asarray(term(np.array([0.0, h, h / 2, -h])), dtype=float)
    except (TypeError, ValueError):  # a term that needs more than s: no slope measured
        return None
    if vals.shape != (4,) or not np.all(np.isfinite(vals)) or vals[0] != 0.0:
        return None
    slope, half = vals[1] / h, vals[2] / (h / 2)
    if not (slope > 0 and abs(slope - half) <= 1e-3 * slope and vals[3] == -vals[1]):
        return None
    return 1.0 / slope


def recorded_site_tasks(names: list[str]) -> list[tuple[str, int, bool]]:
    """``(prefix, task index, is_pose)`` of the end-effector and base tasks the recorder writes
    as ``<prefix>_pos_err`` (and ``<prefix>_ori_err`` for a pose task): ``ee_pose`` or
    ``ee_position``, ``base_pose`` or ``base_position`` (the first of each in the stack)."""
    out = []
    for prefix in ("ee", "base"):
        for kind, pose in ((f"{prefix}_pose", True), (f"{prefix}_position", False)):
            if kind in names:
                out.append((prefix, names.index(kind), pose))
                break
    return out


def _decay_rate(t: np.ndarray, e: np.ndarray) -> float:
    """Minus the least-squares slope of ln e over (t, e) (positive samples only), 1/s; NaN
    with fewer than two such samples or any non-finite one."""
    ok = e > 0
    if np.sum(ok) < 2 or not np.all(np.isfinite(e)):
        return float("nan")
    tt, y = t[ok], np.log(e[ok])
    tc = tt - tt.mean()
    den = float(tc @ tc)
    return float(-(tc @ (y - y.mean())) / den) if den > 0 else float("nan")


def compute_metrics(t, ee_pos, ee_ori, u, thr, mot, limits, dt, transient, status) -> dict:
    """Table 2's metrics after the transient and the input figures of Section 6.

    Position: two-norm of the end-effector position error, mean / max (cm), std (mm);
    orientation: two-norm of the error quaternion's vector part, mean / max / std.
    Energy proxy sum_k u[k]^2 dt over the whole run, thrusters and joints separately.
    Chattering index: mean |u[k+1] - u[k]| / dt (N/s, N m/s) per actuator group; total
    variation sum_k sum_a |u_a[k+1] - u_a[k]| per group.
    ``pos_rate`` (1/s): minus the least-squares slope of ln |e_pos(t)| over the steady state,
    the rate at which the ee position error decays there (negative: it grows). On the sliding
    surface s = 0 of (14) the task error obeys x~_dot = -K_p x~, so SMC's rate is about K'_p;
    unlike the error's level (mean, median) it does not depend on the size of an earlier
    round-off-sensitive excursion (benchmarks/baselines/README.md), so the gate can hold SMC
    to it.
    """
    ss = t >= transient - 1e-12
    nan = float("nan")
    out: dict = {}
    if np.any(ss) and np.all(np.isfinite(ee_pos[ss])):
        p, o = ee_pos[ss], ee_ori[ss]
        out.update(pos_mean_cm=float(p.mean() * 100), pos_max_cm=float(p.max() * 100),
                   pos_std_mm=float(p.std() * 1000), ori_mean=float(o.mean()),
                   ori_max=float(o.max()), ori_std=float(o.std()))
    else:
        out.update(pos_mean_cm=nan, pos_max_cm=nan, pos_std_mm=nan, ori_mean=nan,
                   ori_max=nan, ori_std=nan)
    out["pos_rate"] = _decay_rate(t[ss], ee_pos[ss])
    out["steady_state_samples"] = int(np.sum(ss))
    ok = np.all(np.isfinite(u), axis=1)
    uu = u[ok]
    lo, hi = limits
    for key, idx in (("thrusters", thr), ("joints", mot)):
        x = uu[:, idx] if len(uu) else np.zeros((0, len(idx)))
        out[f"energy_{key}"] = float(np.sum(x**2) * dt)
        out[f"peak_{key}"] = float(np.max(np.abs(x))) if len(x) else nan
        out[f"chattering_{key}"] = (float(np.mean(np.abs(np.diff(x, axis=0))) / dt)
                                    if len(x) > 1 else nan)
        # input total variation sum_k sum_a |u_a[k+1] - u_a[k]| (N, N m), the baselines' metric
        out[f"total_variation_{key}"] = (float(np.sum(np.abs(np.diff(x, axis=0))))
                                         if len(x) > 1 else nan)
        if len(x):
            at = (x >= hi[idx] - 1e-9) | (x <= lo[idx] + 1e-9)
            out[f"saturated_fraction_{key}"] = float(np.mean(at))
        else:
            out[f"saturated_fraction_{key}"] = nan
    return out
