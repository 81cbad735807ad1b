"""Compiled (numba) kernels of the hot path: the same mathematics as the numpy reference.

One stage of the pipeline per module (as MuJoCo's engine_*.c), read top to bottom:

- :mod:`.layout`: every buffer named once (output, workspace, callback context) and the
  records the kernels take (``Params``, ``Tables``, ``State``, ``Buffers``);
- :mod:`.linalg`: Cholesky, L^{-T}, the Gram-matrix Jacobi SVD, y = A x;
- :mod:`.jacobians`: mj_jac / mj_jacDot on cdof, and the model terms C, g, D;
- :mod:`.tasks`: the task stack (x~, J, dJ/dt, x_d derivatives) and v_r with its rate;
- :mod:`.decompose`: the decomposition (7)-(10), compiled as is (:func:`decompose_kernel`)
  and fused with its rates (:func:`decompose_with_rates`); :mod:`.rates`: one block's rates;
  :mod:`.weighted`: one block under a continuous rank rule, with its rates;
- :mod:`.laws`: the laws' task force and torque (12)-(16), the switching codes ``SLIDE_*`` (the law
class -> code
  table is :data:`vmsctl.control.controller.COMPILED_LAWS`: the kernels import no law class);
- :mod:`.allocation`: B(q), lsq_clip and its lstsq fallback;
- :mod:`.fused`: :func:`fused_evaluate`, the stages above in one call;
- :mod:`.callback`: one RK4 stage of the compiled control callback (vmsctl.sim.compiled_callback).

How to add a law, a buffer, a stage: see README.md in this folder. Compilation is cached on
disk (``cache=True``, in ``__pycache__``); numba invalidates a cached function only when its
own file changes, so :func:`_invalidate_stale_cache` drops this package's cache whenever any
of its sources changed (a kernel in one file calls kernels in others).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

#: modules of this package without compiled code (an edit of them keeps the cache)
NOT_KERNELS = ("compiling.py",)


def _invalidate_stale_cache() -> None:
    """Remove this package's numba cache files when the package's sources differ from those
    the cache was built from (one hash over all modules, kept beside the cache)."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha1()
    for p in sorted(here.glob("*.py")):
        if p.name in NOT_KERNELS:
            continue
        h.update(p.name.encode())
        h.update(p.read_bytes())
    key = h.hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernels.sources"
    try:
        if stamp.read_text() == key:
            return
    except OSError:
        pass
    try:
        cache.mkdir(exist_ok=True)
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        stamp.write_text(key)
    except OSError:  # a read-only install: numba falls back to its own locator
        pass


_invalidate_stale_cache()

from . import compiling  # noqa: E402
from .allocation import actuator_map, lsq_clip, lstsq_clip  # noqa: E402
from .callback import (  # noqa: E402
    CB_CALLS,
    CB_EE_KIND,
    CB_EE_NONE,
    CB_EE_POS,
    CB_EE_POSE,
    CB_EE_ROW,
    CB_ERR_M_NOT_PD,
    CB_ERR_WRONG_DATA,
    CB_MODE,
    CB_NEVAL,
    CB_NSTATE,
    CB_SAMPLE_DUE,
    CB_STAGE,
    CB_STATUS,
    CB_W_CLAMPED,
    CB_W_PENDING,
)
from .decompose import decompose_kernel, decompose_with_rates  # noqa: E402
from .fused import (  # noqa: E402
    ALLOC_FALLBACK,
    ERR_M_NOT_PD,
    IP,
    IP_PY_LAW,
    OK,
    VARIANTS,
    fused_evaluate,
    variant,
)
from .jacobians import _model_terms, jac_point, jacdot_point, joint_passive  # noqa: E402
from .jit import HAVE_NUMBA  # noqa: E402
from .laws import (  # noqa: E402
    SLIDE_GSTA,
    SLIDE_NONE,
    SLIDE_SAT,
    SLIDE_SGN,
    sta_advance,
)
from .layout import (  # noqa: E402
    CB,
    CONTEXT,
    OUT,
    WORK,
    Buffers,
    O,
    Params,
    State,
    Tables,
    W,
    context,
    fused_layout,
    layout,
)
from .linalg import gram_svd  # noqa: E402
from .tasks import REF_CONST, REF_SIN, TASK_JOINT, TASK_ORI, TASK_POS, TASK_POSE  # noqa: E402

if HAVE_NUMBA:
    from .callback import (  # noqa: E402, F401
        EVALUATE,
        _cb_disturbance,
        _cb_full_m,
        _i2p,
        _p2i,
        advance_pending,
        cb_stage,
        evaluate_context,
        full_m_from_csr,
    )

# the names the tests of the helpers use
_jac_point, _jacdot_point, _gram_svd = jac_point, jacdot_point, gram_svd


def _cb_alloc_lstsq(out, nv, nu, m, actfp):
    """:func:`.allocation.lstsq_clip` on a buffer of :func:`fused_layout` (nv, m, nu)."""
    lstsq_clip(actfp, out, layout(OUT, nv=nv, m=m, nu=nu)[0])


__all__ = [
    "HAVE_NUMBA", "decompose_kernel", "decompose_with_rates", "fused_evaluate", "fused_layout",
    "layout", "context", "OUT", "WORK", "CONTEXT", "O", "W", "CB", "Params", "Tables", "State",
    "Buffers",
    "OK", "ERR_M_NOT_PD", "ALLOC_FALLBACK", "IP", "IP_PY_LAW",
    "SLIDE_NONE", "SLIDE_SGN", "SLIDE_SAT", "REF_CONST", "REF_SIN", "TASK_JOINT", "TASK_POS",
    "TASK_ORI", "TASK_POSE", "actuator_map", "lsq_clip", "lstsq_clip",
    "CB_STAGE", "CB_STATUS", "CB_NEVAL", "CB_CALLS", "CB_SAMPLE_DUE", "CB_MODE", "CB_EE_ROW",
    "CB_EE_KIND", "CB_NSTATE", "CB_EE_NONE", "CB_EE_POSE", "CB_EE_POS", "CB_ERR_M_NOT_PD",
    "CB_ERR_WRONG_DATA", "_model_terms", "joint_passive",
    "SLIDE_GSTA", "sta_advance", "CB_W_PENDING", "CB_W_CLAMPED",
    "VARIANTS", "variant", "compiling", "EVALUATE",
]
