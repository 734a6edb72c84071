"""``tanh`` as one compiled pass whose bits do not depend on the CPU: the kernels' third way.

The training kernels and the rollouts' field build ``tanh(z) = 1 - 2 / (exp(2z) + 1)`` from
NumPy's ``exp`` (:func:`hnnbook.models.npkernels._tanh_from_exp`). NumPy vectorises its float64
``exp`` only with AVX-512; on an AVX2 CPU it is a scalar libm call, ~5 ns an element, and most of
a G-SympNet step. Here the same formula is one Numba pass with its own ``exp``:

    exp(y) = 2^k · P(r),   k = round(y / ln 2),   r = y − k ln2_hi − k ln2_lo,   |r| <= ln 2 / 2,

``P`` the degree-11 polynomial that interpolates ``exp`` at the 12 Chebyshev nodes of [−ln 2 / 2,
ln 2 / 2] (relative error below 4.3e-18 there; its coefficients computed in 120-bit arithmetic and
rounded once, :data:`_C`; a Taylor polynomial needs degree 13 for as much, and cost 15 % more
here), ``k`` rounded by the 1.5 · 2^52 shift and ``2^k`` assembled from its bits, every multiply-add one ``llvm.fma`` (a
single rounding by definition, vectorised by LLVM where the CPU has FMA). Each element's
arithmetic is therefore a fixed sequence of correctly rounded IEEE operations: the same bits on
every CPU, whatever its vector width, which NumPy's ``exp`` does not promise (its AVX-512 and scalar
paths differ in the last bit). ``tests/test_nptanh.py`` checks the bits against a pure-Python
replay of that sequence (exact ``Fraction`` arithmetic for each fused multiply-add) and the values
against ``math.exp`` and ``np.tanh``.

Accuracy: ``exp`` within 1 ulp of ``math.exp`` on [-40, 40]; ``tanh`` within 4.5e-16 absolute of
``np.tanh`` (the formula's own error, as for NumPy's ``exp``). ``2z`` is clamped to [-40, 40],
where the formula already gives ±1 exactly (tanh(20) = 1 − 8.5e-18); a NaN passes through as NaN.
"""

from __future__ import annotations

import numba
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

#: How this module's passes are compiled: as :data:`hnnbook.models.npkernels.jit` (no fastmath; the
#: fused multiply-adds are explicit).
jit = numba.njit(cache=True, nogil=True, error_model="numpy")

_SHIFT = 6755399441055744.0          # 1.5 · 2^52: y / ln2 + _SHIFT rounds y / ln 2 to an integer in its low bits
_SHIFT_BITS = 0x4338000000000000     # its bits
_LOG2E = 1.4426950408889634
_LN2_HI = 0.6931471803691238         # ln 2's leading 32 bits: k · _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.9082149292705877e-10
#: The interpolating polynomial's coefficients, degree 11 down to 0 (Horner order): the monomial
#: coefficients of the interpolant of ``exp`` at ``(ln 2 / 2) cos(π (k + 1/2) / 12)``, k = 0..11,
#: solved in 120-bit arithmetic (mpmath) and rounded to float64.
_C = (2.5110037605963777e-08, 2.763263963904103e-07, 2.755724091857897e-06, 2.4801485482328494e-05,
      0.00019841269890047113, 0.0013888888952314775, 0.008333333333319601, 0.0416666666664881,
      0.1666666666666668, 0.5000000000000019, 1.0, 1.0)
_C11, _C10, _C9, _C8, _C7, _C6, _C5, _C4, _C3, _C2, _C1, _C0 = _C
#: ``|2z|`` beyond which the formula's ``tanh`` is ±1 exactly.
CLAMP = 40.0


@intrinsic
def _fma(typingctx, a, b, c):
    """``a · b + c`` with one rounding (``llvm.fma.f64``)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)
    return sig, codegen


@intrinsic
def _bits(typingctx, x):
    """The float64 ``x``'s bits as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return sig, codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float64 whose bits are the int64 ``i``."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return sig, codegen


@numba.njit(inline="always")
def exp_small(y):
    """``exp(y)`` for ``|y| <= 700`` (the module docstring's sequence; no range check)."""
    t = _fma(y, _LOG2E, _SHIFT)
    kf = t - _SHIFT
    r = _fma(-kf, _LN2_HI, y)
    r = _fma(-kf, _LN2_LO, r)
    p = _fma(_C11, r, _C10)
    p = _fma(p, r, _C9)
    p = _fma(p, r, _C8)
    p = _fma(p, r, _C7)
    p = _fma(p, r, _C6)
    p = _fma(p, r, _C5)
    p = _fma(p, r, _C4)
    p = _fma(p, r, _C3)
    p = _fma(p, r, _C2)
    p = _fma(p, r, _C1)
    p = _fma(p, r, _C0)
    return p * _from_bits((_bits(t) - _SHIFT_BITS + 1023) << 52)


@numba.njit(inline="always")
def tanh_of_double(y):
    """``tanh(y / 2) = 1 - 2 / (exp(y) + 1)``: the caller passes ``y = 2z``."""
    if y > CLAMP:
        y = CLAMP
    elif y < -CLAMP:
        y = -CLAMP
    return 1.0 - 2.0 / (exp_small(y) + 1.0)


@jit
def exp_1d(y, out):
    """``out = exp(y)`` elementwise for ``|y| <= 700`` (1-D arrays; for the tests and benchmarks)."""
    for i in range(y.shape[0]):
        out[i] = exp_small(y[i])


@jit
def _tanh_flat(zf):
    """``zf = tanh(zf / 2)`` in place (1-D): the one loop LLVM vectorises best (a 2-D loop with the
    bias inside runs ~1.5x slower at the kernels' widths)."""
    for i in range(zf.shape[0]):
        zf[i] = tanh_of_double(zf[i])


@jit
def tanh_(z):
    """``z = tanh(z)`` in place (2-D, C-contiguous)."""
    zf = z.reshape(-1)
    for i in range(zf.shape[0]):
        zf[i] = 2.0 * zf[i]
    _tanh_flat(zf)


@jit
def add_row_tanh(z, b):
    """``z = tanh(z + b)`` in place (2-D, C-contiguous), ``b`` broadcast along rows (batch-major layers)."""
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            z[i, j] = 2.0 * (z[i, j] + b[j])
    _tanh_flat(z.reshape(-1))


@jit
def tanh_into(z, out):
    """``out = tanh(z)`` (2-D, both C-contiguous, of one shape)."""
    zf, of = z.reshape(-1), out.reshape(-1)
    for i in range(zf.shape[0]):
        of[i] = 2.0 * zf[i]
    _tanh_flat(of)
