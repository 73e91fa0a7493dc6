"""Numerics shared by every network: flushing float32 denormals on the calling thread.

float32 values below 1.2e-38 (denormals) appear in the gradients and momentum of a value
network as it converges, and each operation on one costs ~100x a normal one on x86, which
made the learner's update 1.6-5x slower in our measurements. The learner's updates and the
networks' forward passes for action selection run inside :func:`flush_denormals` (a change
of at most 1.2e-38 per value).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch

_flush_depth = 0


@contextlib.contextmanager
def flush_denormals() -> Iterator[None]:
    """Within the block, torch's CPU float ops on this thread flush denormals to zero.

    (``torch.set_flush_denormal``, i.e. the FTZ/DAZ flags of the calling thread; they also
    apply to numba code on that thread, so only torch work is put inside.) Nestable.
    """
    global _flush_depth
    if _flush_depth == 0:
        torch.set_flush_denormal(True)
    _flush_depth += 1
    try:
        yield
    finally:
        _flush_depth -= 1
        if _flush_depth == 0:
            torch.set_flush_denormal(False)
