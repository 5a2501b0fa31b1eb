"""Explicit vector instructions for the small dense products of the time steps.

numba's loop vectoriser handles a product taken column by column (the loop over the rows is
independent) but keeps the sums in memory and, for a dozen rows, spends more on its run-time
checks and remainder loops than on the arithmetic; its SLP vectoriser, which would pack
independent scalar sums, is off by default.  :func:`transposed_products` writes the loop in
LLVM IR with the sums of 4, 8 or 12 rows in 4-wide vector registers: each entry is still

    y_i = c_i + sum_j (A^T_ji x_j + B^T_ji z_j)      (j = 0, 1, ..., n-1, in this order)

each lane adding the same products in the same order as the scalar loop, without fused
multiply-adds (LLVM fuses none without fast-math flags): the results are bit for bit those
of the scalar loop.
"""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

__all__ = ["transposed_products"]

_F64 = ir.DoubleType()
_V4 = ir.VectorType(_F64, 4)
_LANES = 4


def _rows_block(vectors: int):
    """The intrinsic that computes rows i .. i + 4 vectors - 1 of y (:func:`transposed_products`)
    with ``vectors`` 4-wide sums."""

    @intrinsic
    def rows(typingctx, a_t, b_t, c, x, z, y, i0):
        if any(getattr(t, "layout", None) != "C" for t in (a_t, b_t, c, x, z, y)):
            # the vector loads take 4 consecutive entries: only contiguous rows qualify
            raise TypingError("transposed_products: the arrays must be C-contiguous")

        def codegen(context, builder, sig, args):
            arrays = [context.make_array(ty)(context, builder, value)
                      for ty, value in zip(sig.args[:6], args[:6], strict=True)]
            layouts = [ty.layout for ty in sig.args[:6]]

            def ptr(k, inds):
                ary = arrays[k]
                return cgutils.get_item_pointer2(
                    context, builder, ary.data, cgutils.unpack_tuple(builder, ary.shape),
                    cgutils.unpack_tuple(builder, ary.strides), layouts[k], inds)

            def vptr(k, inds):        # 4 consecutive entries (C-contiguous rows)
                return builder.bitcast(ptr(k, inds), _V4.as_pointer())

            i = args[6]
            starts = [builder.add(i, ir.Constant(i.type, _LANES * k)) for k in range(vectors)]
            sums = [cgutils.alloca_once(builder, _V4) for _ in range(vectors)]
            for s, ik in zip(sums, starts, strict=True):
                builder.store(builder.load(vptr(2, [ik]), align=8), s)
            splat = ir.Constant(ir.VectorType(ir.IntType(32), _LANES), [0] * _LANES)
            undef = ir.Constant(_V4, ir.Undefined)
            lane0 = ir.Constant(ir.IntType(32), 0)
            n = builder.extract_value(arrays[0].shape, 0)
            with cgutils.for_range(builder, n) as loop:
                j = loop.index
                xj = builder.shuffle_vector(
                    builder.insert_element(undef, builder.load(ptr(3, [j])), lane0), undef, splat)
                zj = builder.shuffle_vector(
                    builder.insert_element(undef, builder.load(ptr(4, [j])), lane0), undef, splat)
                for s, ik in zip(sums, starts, strict=True):
                    ax = builder.fmul(builder.load(vptr(0, [j, ik]), align=8), xj)
                    bz = builder.fmul(builder.load(vptr(1, [j, ik]), align=8), zj)
                    term = builder.fadd(ax, bz)
                    builder.store(builder.fadd(builder.load(s), term), s)
            for s, ik in zip(sums, starts, strict=True):
                builder.store(builder.load(s), vptr(5, [ik]), align=8)
            return context.get_dummy_value()

        return types.void(a_t, b_t, c, x, z, y, i0), codegen

    return rows


_rows4, _rows8, _rows12 = _rows_block(1), _rows_block(2), _rows_block(3)


@njit(cache=True, inline="always")
def transposed_products(a_t, b_t, c, x, z, y):
    """y = c + A x + B z from the transposes a_t = A^T, b_t = B^T (n x n, C-contiguous; c,
    x, z, y of length n, y not x or z): y_i = c_i + sum_j (a_t[j, i] x_j + b_t[j, i] z_j),
    the terms added in the order j = 0 .. n-1, twelve, eight or four rows at a time in
    vector registers, the last n mod 4 rows one at a time (module docstring)."""
    n = x.size
    i = 0
    while i + 12 <= n:
        _rows12(a_t, b_t, c, x, z, y, i)
        i += 12
    if i + 8 <= n:
        _rows8(a_t, b_t, c, x, z, y, i)
        i += 8
    if i + 4 <= n:
        _rows4(a_t, b_t, c, x, z, y, i)
        i += 4
    for k in range(i, n):
        s = c[k]
        for j in range(n):
            s += a_t[j, k] * x[j] + b_t[j, k] * z[j]
        y[k] = s
