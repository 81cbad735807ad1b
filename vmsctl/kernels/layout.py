"""Every buffer of the compiled path, named once (the idea of MuJoCo's ``mjxmacro.h``).

Three tables, each a tuple of ``(name, rows, cols)`` with sizes as expressions of the problem's
dimensions (``m`` task rows, ``nv`` dofs, ``nu`` actuators, ``r`` tasks, ``nmax`` the largest
task, ``nb`` bodies, ``ns`` damped shapes; ``cols`` 0 for a vector):

- :data:`OUT`: the fused evaluation's output buffer (what the controller reads back);
- :data:`WORK`: its float workspace (kept between calls: it carries the SVD warm starts);
- :data:`CONTEXT`: the arrays the compiled callback finds by address (dtype and rank each).

From them derive: the sizes and offsets (:func:`layout`, one int64 row ``[offset, rows,
cols]`` per name, computed once per controller), the IntEnums :data:`O`, :data:`W` and
:data:`CB` that the kernels index by (``view2(ws, wl, W.Jtr)``), the controller's named views
(:func:`fused_layout`) and the callback's context. Adding a buffer is one row here.
"""

from __future__ import annotations

from collections import namedtuple
from enum import IntEnum

import numpy as np

from .carve import carve1, carve2
from .jit import jit

__all__ = ["OUT", "WORK", "CONTEXT", "O", "W", "CB", "context", "layout", "fused_layout", "Params",
           "Tables", "State", "Buffers", "view1", "view2", "view_n"]

OUT = (
    ("tau", "nv", 0), ("u", "nu", 0), ("achieved", "nv", 0), ("residual", "nv", 0),
    ("saturated", "nu", 0), ("error", "m", 0), ("s", "m", 0), ("v", "m", 0), ("v_r", "m", 0),
    ("vr_dot", "m", 0), ("J", "m", "nv"), ("M", "nv", "nv"), ("B", "nv", "nu"),
    ("Jbar_pinv", "nv", "m"), ("Jp_dot", "nv", "m"), ("C", "nv", "nv"), ("D", "nv", "nv"),
    ("g", "nv", 0),
    # the task-space baselines (taskspace.task_space_law): OSC's a / TPIK's zeta_r_dot, TPIK's
    # zeta_r and zeta_r - zeta
    ("ts_acc", "nv", 0), ("zeta_r", "nv", 0), ("zeta_err", "nv", 0),
)

WORK = (
    # model terms (jacobians.model_terms): per-body rows and the damped shapes' rows
    ("P", "6*nb", "nv"), ("Q", "6*nb", "nv"), ("S", "6*ns", "nv"), ("Iw", 3, 3), ("WI", 3, 3),
    # the task stack (tasks.stack): a site Jacobian [jp; jr], its rate, scalars
    ("jw", 6, "nv"), ("jwd", 6, "nv"), ("sw", 48, 0), ("Jd", "m", "nv"), ("xd", "m", 0),
    ("xdd", "m", 0),
    # the decomposition (decompose.decompose_with_rates); L W = Cholesky factor, L^{-T}
    ("L", "nv", "nv"), ("Linv_T", "nv", "nv"), ("Md", "nv", "nv"), ("Jtr", "m", "nv"),
    ("proj", "m", "m"), ("projd", "m", "m"), ("Lam", "m", "m"), ("svs", "m", 0),
    ("Uw", "r*nmax", "nmax"), ("uval", "r", 0),
    ("JL", "m", "nv"), ("JLd", "m", "nv"), ("JLt", "m", "nv"), ("Ptil", "nv", "nv"),
    ("Ptd", "nv", "nv"), ("Phi", "nv", "nv"), ("Wd", "nv", "nv"), ("E1", "nv", "nv"),
    ("Ainv", "nv", "m"), ("Ainvd", "nv", "m"), ("A", "nmax", "nv"), ("Ad", "nmax", "nv"),
    ("Xd", "nmax", "nv"), ("Vt", "nmax", "nv"), ("Vs", "nmax", "nv"), ("Qd", "nmax", "nv"),
    ("U", "nmax", "nmax"), ("US", "nmax", "nmax"), ("Ucp", "nmax", "nmax"),
    ("Yw", "nmax", "nmax"), ("Bw", "nmax", "nmax"), ("Hw", "nmax", "nmax"), ("Sv", "nmax", 0),
    ("SS", "nmax", 0), ("nrm", "nmax", 0), ("pt", "nv", 0),
    # one block's rates (rates.block_rate), reshaped to the block's n rows
    ("Xp", "nv*nmax", 0), ("Xdc", "nv*nmax", 0), ("Qc", "nv*nmax", 0), ("Q2", "nv*nmax", 0),
    ("Xr", "nv*nmax", 0), ("Xpd", "nv*nmax", 0), ("Ec", "nv", "nv"), ("Zc", "nmax*nmax", 0),
    ("Lb", "nmax*nmax", 0), ("Hc", "nmax*nmax", 0), ("XQ", "nmax*nmax", 0),
    # a block under a continuous rank rule (weighted.weighted_block): h, dh/ds, h/s, h/s^2
    ("hq", "4*nmax", 0), ("Pw", "nmax", "nmax"), ("Cw", "nmax", "nmax"), ("Ew", "nmax", "nmax"),
    ("Hr", "nmax", "nv"), ("Zr", "nmax", "nv"),
    # the reference velocity and its rate (tasks.reference_velocity)
    ("y", "m", 0), ("yd", "m", 0), ("pe", "m", 0), ("ped", "m", 0), ("kpe", "m", 0),
    ("kped", "m", 0), ("ed", "m", 0), ("z", "nv", 0), ("zd", "nv", 0),
    # the law (laws.task_force, laws.torque)
    ("K", "nv", "nv"), ("KJ", "nv", "m"), ("KJt", "nv", "m"), ("F", "m", 0), ("ps", "m", 0),
    ("kds", "m", 0), ("phi", "m", 0), ("pphi", "m", 0), ("kss", "m", 0), ("ly", "nv", 0),
    ("X1", "nv", 0), ("Xi", "nv", 0), ("jf", "nv", 0),
    # the allocation (allocation.lsq_clip)
    ("G", "nv", "nv"), ("LG", "nv", "nv"), ("yv", "nv", 0),
    # LawInputs for a law in Python (laws.law_inputs; read by controller._FastPath)
    ("Jbar", "m", "nv"), ("Gamma_d", "m", "m"), ("Gamma_s", "m", "m"), ("Delta_d", "m", "m"),
    ("Delta_nd", "m", "m"), ("K_d", "m", "m"), ("K_s", "m", "m"), ("PK", "m", "m"),
    # the task-space baselines (taskspace.task_space_law): inputs written by the controller
    # (tsp = [law code, k_v, k_i, lambda_max, dls_eps, 0, 0, 0], per-element gains, TPIK's held
    # state z), then scratch
    ("tsp", 8, 0), ("tkp", "m", 0), ("tkd", "m", 0), ("tz", "nv", 0), ("tjz", "m", 0),
    ("tL", "nv", "nv"), ("tLi", "nv", "nv"), ("tJL", "m", "nv"), ("tN", "nv", "nv"),
    ("tNV", "nv", "nmax"), ("tA", "nmax", "nv"), ("tU", "nmax", "nmax"), ("tVt", "nmax", "nv"),
    ("tG", "nmax", "nmax"), ("tT", "nmax", "nmax"), ("tUc", "nmax", "nmax"), ("tS", "nmax", 0),
    ("tn", "nmax", 0), ("tr", "nmax", 0), ("trd", "nmax", 0), ("tb", "nv", 0), ("tq", "nv", 0),
    ("tw", "nv", 0),
    # the dofs' axis rates (jacobians.dof_rates), formed once per state for all Jacobian rates
    ("cdd", "nv", 6),
    # B^T for the allocation's B B^T as a plain product (allocation.lsq_clip)
    ("BT", "nu", "nv"),
)

# the kernel's inputs as records (numba passes a namedtuple of arrays as one argument; its
# fields are the callback context's names below)
# the controller's; sta_w, sta_k, sta_p: the super-twisting law's held state w (m), gains
# [k1; k2; k3] per element (3 x m) and [anti_windup, w_max, dt, S = Lambda] (kernels.laws;
# zeros for the other laws)
Params = namedtuple("Params", "ip fsc dims offs tasks tfp Kp Kd Ks sta_w sta_k sta_p")
Tables = namedtuple("Tables", "bodies bfp dof_parent dof_quat dof_body geoms gfp boxes bxfp "
                    "actfp dmp spi spf")  # the model's static tables (dmp: dof_damping, or
# empty; spi, spf: the joint springs' rows [type, qposadr, dofadr] and [k, q_spring (7)],
# jacobians.joint_passive)
State = namedtuple("State", "qpos qvel M0 xipos ximat cdof cdof_dot cvel subtree_com "
                   "site_xpos site_xmat geom_xpos actuator_moment moment_rownnz "
                   "moment_rowadr moment_colind")  # MjData's arrays (M0: the dense inertia)
Buffers = namedtuple("Buffers", "out ranks ws olay wlay")  # output, ranks, workspace, layouts

_F, _I, _J = "f8", "i8", "i4"
# (name, dtype, ndim) of each array of the callback's context, in order
CONTEXT = (
    ("ip", _I, 1), ("fsc", _F, 1), ("dims", _I, 1), ("offs", _I, 1), ("tasks", _I, 2),
    ("tfp", _F, 2), ("Kp", _F, 2), ("Kd", _F, 2), ("Ks", _F, 2),
    ("sta_w", _F, 1), ("sta_k", _F, 2), ("sta_p", _F, 1),
    ("bodies", _I, 2), ("bfp", _F, 2), ("dof_parent", _I, 1), ("dof_quat", _I, 1),
    ("dof_body", _I, 1), ("geoms", _I, 2), ("gfp", _F, 2), ("boxes", _I, 2), ("bxfp", _F, 2),
    ("actfp", _F, 2), ("dmp", _F, 1), ("spi", _I, 2), ("spf", _F, 2),
    ("qpos", _F, 1), ("qvel", _F, 1), ("M0", _F, 2), ("xipos", _F, 2), ("ximat", _F, 2),
    ("cdof", _F, 2), ("cdof_dot", _F, 2), ("cvel", _F, 2), ("subtree_com", _F, 2),
    ("site_xpos", _F, 2), ("site_xmat", _F, 2), ("geom_xpos", _F, 2),
    ("actuator_moment", _F, 1), ("moment_rownnz", _J, 1), ("moment_rowadr", _J, 1),
    ("moment_colind", _J, 1),
    ("out", _F, 1), ("ranks", _I, 1), ("ws", _F, 1), ("olay", _I, 2), ("wlay", _I, 2),
    ("M", _F, 1), ("M_rownnz", _J, 1), ("M_rowadr", _J, 1), ("M_colind", _J, 1),
    ("ctrl", _F, 1), ("qfrc_applied", _F, 1), ("xmat", _F, 2), ("state", _I, 1),
    ("last_out", _F, 1), ("last_ranks", _I, 1), ("u_hold", _F, 1), ("err_buf", _F, 1),
    ("dist", _F, 2), ("dsc", _F, 1), ("summary", _F, 1),
    # the chunked loop (vmsctl.sim.compiled_callback.CompiledCallback.bind_run): the run's per-step
    # records written at stage 1 (u, |x~_ee,pos|, |x~_ee,ori|, max |x~|, rank switched), the
    # previous step's ranks, MuJoCo's warning counters (mjWarningStat: lastinfo, number) and
    # [sim.max_error]
    ("run_u", _F, 2), ("run_ee_pos", _F, 1), ("run_ee_ori", _F, 1), ("run_emax", _F, 1),
    ("run_switch", _I, 1), ("run_prev_ranks", _I, 1), ("run_warn", _J, 2), ("run_fsc", _F, 1),
)
assert tuple(n for n, _, _ in CONTEXT[:len(Params._fields + Tables._fields + State._fields)]) \
    == Params._fields + Tables._fields + State._fields

O = IntEnum("O", [(n, i) for i, (n, _, _) in enumerate(OUT)])
W = IntEnum("W", [(n, i) for i, (n, _, _) in enumerate(WORK)])
CB = IntEnum("CB", [(n, i) for i, (n, _, _) in enumerate(CONTEXT)])


def context(arrays: dict, head=(0, 0), upto: str | None = None) -> np.ndarray:
    """The int64 context ``[*head, (address, n0, n1) per array of CONTEXT]`` (up to and
    including ``upto``), checking each array's dtype, rank and C order. The caller keeps the
    arrays alive as long as the context is used."""
    ctx = [int(h) for h in head]
    for name, dtype, ndim in CONTEXT:
        a = arrays[name]
        want = np.dtype(dtype)
        if a.dtype != want or not a.flags.c_contiguous or a.ndim != ndim:
            raise TypeError(f"compiled context: {name} is {a.dtype} {a.shape}, expected "
                            f"C-contiguous {want.name} of rank {ndim}")
        ctx += [int(a.ctypes.data), a.shape[0], a.shape[1] if ndim == 2 else 0]
        if name == upto:
            break
    return np.array(ctx, dtype=np.int64)


def layout(table, **dims) -> tuple[np.ndarray, int]:
    """(rows ``[offset, rows, cols]`` per name of ``table``, total size) at these dimensions."""
    rows, o = [], 0
    for _, n0, n1 in table:
        a = int(eval(str(n0), {}, dims))  # noqa: S307 - the table's own size expressions
        b = int(eval(str(n1), {}, dims))  # noqa: S307
        rows.append([o, a, b])
        o += a * max(b, 1)
    return np.array(rows, dtype=np.int64).reshape(-1, 3), o


def fused_layout(nv, m, nu):
    """Offsets of the fused evaluation's output buffer: name -> (start, size), and "size"."""
    lay, size = layout(OUT, nv=nv, m=m, nu=nu)
    out = {name: (int(r[0]), int(r[1] * max(r[2], 1)))
           for (name, _, _), r in zip(OUT, lay, strict=True)}
    out["size"] = (size, 0)
    return out


@jit
def view1(buf, lay, k):
    """Slot k of a buffer as a vector (a borrowed view, :mod:`.carve`: for compiled callers
    only, never returned to Python)."""
    return carve1(buf, lay[k, 0], lay[k, 1] * max(lay[k, 2], 1))


@jit
def view2(buf, lay, k):
    """Slot k of a buffer as its (rows, cols) matrix (borrowed, as :func:`view1`)."""
    return carve2(buf, lay[k, 0], lay[k, 1], lay[k, 2])


@jit
def view_n(buf, lay, k, n0, n1):
    """The first n0 * n1 entries of slot k as an (n0, n1) matrix (a block's size)."""
    return carve2(buf, lay[k, 0], n0, n1)
