"""Elementwise math that gives the same bits on every x86-64 host.

numpy picks its loops for transcendental functions by the CPU at run time: on a host with
AVX-512 its ``arctan2`` is a SIMD routine whose last bit differs from the C library's for
some inputs, elsewhere it is the C library's. An angle computed by numpy on one host and by
a compiled kernel (always the C library) on another then differs, and an ORCA crowd, whose
decisions switch on such bits, walks another path after a while. These ufuncs call the C
library (``math.atan2`` compiled by numba) on every host, and every angle of the simulator,
the scenarios and the envs is taken through them.
"""

from __future__ import annotations

import math

import numba as nb


@nb.vectorize(["float64(float64, float64)"], cache=True)
def atan2(y: float, x: float) -> float:
    """The angle (rad, in [-pi, pi]) of the vector (x, y), broadcast like numpy's
    ``arctan2``, with the C library's ``atan2`` values (float64)."""
    return math.atan2(y, x)
