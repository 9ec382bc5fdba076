"""An exponential the compiled core can vectorise.

numba compiles ``math.exp`` to a call of libm's ``exp``. LLVM vectorises a loop of such calls
only with a vector maths library (Intel's SVML), which the llvmlite wheels on PyPI do not
have, so the ANFIS damper's Gaussian memberships (about 270 exponentials a car-period) were
evaluated one call at a time. :func:`exp` is the same function in plain arithmetic that LLVM
can put into vector registers:

1. range reduction: x = k ln 2 + r with k = round(x / ln 2) and |r| <= ln 2 / 2, ln 2 split
   into a part whose product with k is exact (Cody and Waite's two-constant reduction);
2. exp(r) by its Taylor polynomial of degree 13 (the first omitted term, r^14 / 14!, is below
   4e-18 relative on |r| <= ln 2 / 2), evaluated by Estrin's scheme (a tree of multiply-adds
   four deep, so that neighbouring exponentials overlap);
3. the scale 2^k made from its bits by the 1.5 2^52 shift (no float-to-integer conversion).

Against numpy's ``exp`` it was within 2 ulp over -708.39 <= x <= 709.78 (0.65 % of a dense
grid more than 1 ulp off). Below -708.40 it gives 0 (numpy: subnormals), above 709.78 inf, and
a NaN gives NaN.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from mr_suspension_env.base.jit import jit

#: 1 / ln 2.
INV_LN2 = 1.4426950408889634
#: ln 2 in two parts: LN2_HI has 32 significant bits, so k LN2_HI is exact for |k| < 2^20.
LN2_HI = 0.6931471803691238
LN2_LO = 1.9082149292705877e-10
#: Below LOW the result is flushed to 0 (numpy's would be subnormal), above HIGH it is inf.
LOW = -708.3964185322641  # ln of the smallest normal float64, 2^-1022
HIGH = 709.782712893384  # ln of the largest float64
#: 1 / n! for n = 13 ... 2, the Taylor coefficients of exp above the linear term.
_C13 = 1.0 / 6227020800.0
_C12 = 1.0 / 479001600.0
_C11 = 1.0 / 39916800.0
_C10 = 1.0 / 3628800.0
_C9 = 1.0 / 362880.0
_C8 = 1.0 / 40320.0
_C7 = 1.0 / 5040.0
_C6 = 1.0 / 720.0
_C5 = 1.0 / 120.0
_C4 = 1.0 / 24.0
_C3 = 1.0 / 6.0
_C2 = 0.5


@intrinsic
def _float_bits(typingctx, value):
    """The IEEE 754 bits of the float64 ``value`` as an int64 (a bitcast, no conversion)."""
    if value != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@intrinsic
def _bits_as_float(typingctx, bits):
    """The float64 whose IEEE 754 bits are the int64 ``bits``."""
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


#: 1.5 2^52: for an integer-valued float k with |k| < 2^51 the bits of k + SHIFTER are those
#: of SHIFTER plus k, which gives k as an integer without a float-to-integer conversion (which
#: AVX2 has no vector instruction for).
SHIFTER = 6755399441055744.0
_SHIFTER_BITS = 0x4338000000000000


@jit
def _power_of_two(k):
    """2.0 ** k for an integer-valued float -1022 <= k <= 1023, from its exponent bits."""
    return _bits_as_float((_float_bits(k + SHIFTER) - _SHIFTER_BITS + 1023) << 52)


@jit
def exp(x):
    """e ** x for a float64 x, in plain arithmetic (module docstring)."""
    xc = LOW if x < LOW else x  # NaN compares false and passes through
    xc = HIGH if xc > HIGH else xc
    k = math.floor(xc * INV_LN2 + 0.5)
    r = (xc - k * LN2_HI) - k * LN2_LO
    # Estrin's scheme: the polynomial as a tree of multiply-adds four deep, instead of
    # Horner's chain of thirteen, so that the exponentials of neighbouring memberships overlap
    r2 = r * r
    r4 = r2 * r2
    p = ((1.0 + r) + (_C2 + _C3 * r) * r2) + ((_C4 + _C5 * r) + (_C6 + _C7 * r) * r2) * r4
    p += (((_C8 + _C9 * r) + (_C10 + _C11 * r) * r2) + (_C12 + _C13 * r) * r4) * (r4 * r4)
    top = k > 1023.0  # 2^1024 has no float64: 2 2^1023 instead
    y = p * _power_of_two(k - 1.0 if top else k) * (2.0 if top else 1.0)
    y = 0.0 if x < LOW else y
    return math.inf if x > HIGH else y
