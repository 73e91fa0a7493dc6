"""A vectorisable double-precision ``exp`` for the numba kernels.

``math.exp`` compiles to a libm call that LLVM cannot vectorise, and the two
exponentials per agent pair dominate the social-force cost. :func:`exp` uses
Cody-Waite range reduction (x = k ln2 + r, |r| <= ln2/2), a degree-13 Taylor polynomial
and a bit-built 2^k, all plain arithmetic that LLVM vectorises. It agrees with libm to
within 1 ulp over [-708, 709] (tested); below -708 it returns exp(-708) ~ 3e-308 (the
forces are then far below any meaningful value), above 709.78 it returns exp(709.78).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_X_MIN = -708.0
_X_MAX = 709.78


@intrinsic
def _int64_bits_as_float64(typingctx, bits):
    """Reinterpret the bits of an int64 as a float64 (no conversion)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@nb.njit(cache=True, inline="always", error_model="numpy")
def exp(x):
    """e**x to within 1 ulp for x in [-708, 709.78] (clamped outside)."""
    x = min(max(x, _X_MIN), _X_MAX)
    k = math.floor(x * _LOG2E + 0.5)
    r = (x - k * _LN2_HI) - k * _LN2_LO
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    # 2^k built as 2 * 2^(k-1) so that k = 1024 (x near the overflow limit) stays finite
    return p * _int64_bits_as_float64((np.int64(k) + 1022) << 52) * 2.0


@nb.njit(cache=True, error_model="numpy")
def exp_array(x):
    """Element-wise :func:`exp` of a 1-D float64 array (for tests and tools)."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        out[i] = exp(x[i])
    return out
