"""Bit-for-bit equalities the kernels' speed-ups rely on (vmsctl/kernels/README.md, "Speed
without changing a bit"): a plain BLAS product equals the transposed-factor one it replaced,
and the interleaved L^{-T} equals the one-row-at-a-time recurrence."""

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from vmsctl.kernels.linalg import inv_lower_T  # noqa: E402


@numba.njit(cache=False)
def _dot_transposed(X, Y, out):
    np.dot(X, Y.T, out)  # OpenBLAS's general path (dgemm "tn", k < 32)


@numba.njit(cache=False)
def _dot_plain(X, YT, out):
    np.dot(X, YT, out)  # the small kernel


def _inv_lower_T_rows(L):
    """L^{-T} one row at a time (the form on main before the interleaving)."""
    n = L.shape[0]
    W = np.zeros((n, n))
    for j in range(n):
        W[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * W[j, k]
            W[j, i] = s / L[i, i]
    return W


def _bits(a):
    return np.ascontiguousarray(a).view(np.int64)


def _openblas_core() -> str | None:
    """The kernel family of scipy's OpenBLAS (what numba's np.dot calls), e.g. ``SkylakeX``;
    None where it cannot be asked."""
    import ctypes
    from pathlib import Path

    import scipy

    libs = Path(scipy.__file__).parent.parent / "scipy.libs"
    for path in sorted(libs.glob("*openblas*.so*")):
        try:
            f = getattr(ctypes.CDLL(str(path)), "scipy_openblas_get_corename", None)
        except OSError:
            continue
        if f is not None:
            f.restype = ctypes.c_char_p
            return f().decode()
    return None


#: the OpenBLAS kernels on which the plain and the transposed-factor products were measured
#: equal bit for bit (2026-12-16); with other kernels (another CPU) they agree to round-off,
#: and the gates' tolerances are what holds there
_MEASURED_CORES = ("SkylakeX",)


@pytest.mark.parametrize("m, k, n", [(14, 14, 14), (6, 14, 6), (2, 14, 2), (14, 15, 14),
                                     (8, 9, 8)])
def test_plain_product_equals_transposed_factor(m, k, n):
    rng = np.random.default_rng(7)
    for _ in range(40):
        X = rng.standard_normal((m, k)) * 10.0 ** rng.uniform(-3, 3, (m, k))
        Y = rng.standard_normal((n, k)) * 10.0 ** rng.uniform(-3, 3, (n, k))
        a, b = np.empty((m, n)), np.empty((m, n))
        _dot_transposed(X, Y, a)
        _dot_plain(X, np.ascontiguousarray(Y.T), b)
        # round-off: relative to the sum of |terms| (an entry that cancels may lose digits)
        assert np.all(np.abs(a - b) <= 1e-13 * (np.abs(X) @ np.abs(Y).T))
        if _openblas_core() in _MEASURED_CORES:
            np.testing.assert_array_equal(_bits(a), _bits(b))


@pytest.mark.parametrize("n", [1, 2, 3, 6, 9, 13, 14])
def test_inv_lower_T_bit_for_bit(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, n))
    L = np.linalg.cholesky(A @ A.T + n * np.eye(n))
    W = np.full((n, n), 5.0)  # every entry is written
    inv_lower_T(L, W)
    np.testing.assert_array_equal(_bits(W), _bits(_inv_lower_T_rows(L)))
    np.testing.assert_allclose(W, np.linalg.inv(L).T, rtol=1e-12, atol=1e-14)
