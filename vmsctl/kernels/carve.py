"""Views into the flat buffers without numba's reshape: :func:`carve1` / :func:`carve2` return
buf[o:o+n] / buf[o:o+n0*n1] as a C-contiguous (n0, n1) matrix, the data, shape and strides
that slicing and ``reshape`` give, built directly, as a *borrowed* view: it holds no
reference to the buffer's owner (no meminfo), so creating and dropping it costs no atomic
reference-count update. Valid while the buffer is alive, i.e. within the kernel call that
carved it (the kernels only keep views in locals); for compiled code only, never to be
returned to Python.

Why: ``buf[o:o+k].reshape((n0, n1))`` in compiled code calls numba's C helper
``numba_attempt_nocopy_reshape`` (stride bookkeeping for the general case), slicing
normalises its bounds, and each view's owner reference is taken and released atomically; the
kernels take some 150 views per evaluation, and these were about 3-4 us of a ~33 us control
stage (measured with perf on the AIAUV, 2026-12-16). The bounds are checked here (one
comparison) instead.
"""

from __future__ import annotations

from .jit import HAVE_NUMBA

__all__ = ["carve1", "carve2"]


def _carve1_py(buf, o, n):
    return buf[o:o + n]


def _carve2_py(buf, o, n0, n1):
    return buf[o:o + n0 * n1].reshape((n0, n1))


if HAVE_NUMBA:
    from numba.core import cgutils, types
    from numba.core.imputils import impl_ret_borrowed
    from numba.extending import intrinsic

    def _codegen(ndim):
        def codegen(context, builder, sig, args):
            # imported when compiling only: numba.np.arrayobj costs a job ~60 ms to import
            from numba.np.arrayobj import make_array, populate_array

            bufty, retty = sig.args[0], sig.return_type
            src = make_array(bufty)(context, builder, args[0])
            intp = context.get_value_type(types.intp)
            off = context.cast(builder, args[1], sig.args[1], types.intp)
            dims = [context.cast(builder, v, t, types.intp)
                    for v, t in zip(args[2:], sig.args[2:], strict=True)]
            itemsize = context.get_constant(types.intp,
                                            context.get_abi_sizeof(
                                                context.get_data_type(bufty.dtype)))
            strides = [itemsize] if ndim == 1 else [builder.mul(dims[1], itemsize), itemsize]
            ary = make_array(retty)(context, builder)
            populate_array(ary, data=builder.gep(src.data, [off]),
                           shape=cgutils.pack_array(builder, dims, ty=intp),
                           strides=cgutils.pack_array(builder, strides, ty=intp),
                           itemsize=itemsize,
                           meminfo=cgutils.get_null_value(src.meminfo.type),
                           parent=cgutils.get_null_value(src.parent.type))
            return impl_ret_borrowed(context, builder, retty, ary._getvalue())
        return codegen

    @intrinsic
    def _raw1(typingctx, buf, o, n):
        return types.Array(buf.dtype, 1, "C")(buf, o, n), _codegen(1)

    @intrinsic
    def _raw2(typingctx, buf, o, n0, n1):
        return types.Array(buf.dtype, 2, "C")(buf, o, n0, n1), _codegen(2)

    from .jit import jit

    @jit
    def carve1(buf, o, n):
        """buf[o:o+n] (n >= 0, o + n <= len(buf); else IndexError)."""
        if o < 0 or n < 0 or o + n > buf.shape[0]:
            raise IndexError("carve1: slot outside the buffer")
        return _raw1(buf, o, n)

    @jit
    def carve2(buf, o, n0, n1):
        """buf[o:o+n0*n1].reshape((n0, n1)) (C order; in range, else IndexError)."""
        if o < 0 or n0 < 0 or n1 < 0 or o + n0 * n1 > buf.shape[0]:
            raise IndexError("carve2: slot outside the buffer")
        return _raw2(buf, o, n0, n1)
else:  # pragma: no cover
    carve1, carve2 = _carve1_py, _carve2_py

