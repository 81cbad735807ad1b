"""Deprecated: the kernels are the package :mod:`vmsctl.kernels` (this name is kept for code
written against it; import from ``vmsctl.kernels``)."""

from .kernels import *  # noqa: F403
from .kernels import (  # noqa: F401
    HAVE_NUMBA,
    _cb_alloc_lstsq,
    _gram_svd,
    _jac_point,
    _jacdot_point,
    _model_terms,
)

if HAVE_NUMBA:
    from .kernels import _cb_disturbance, _cb_full_m, _i2p, _p2i, cb_stage  # noqa: F401
