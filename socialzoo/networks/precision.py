"""The arithmetic precision of a value network's forward pass during action selection.

``float32`` (the default) is what every network is trained and reported in. ``bfloat16``
runs the forward's matrix products under :func:`torch.autocast` in bfloat16 (8 bits of
mantissa), for hosts with native bfloat16 arithmetic (x86 with AVX-512 BF16 or AMX, or a
CUDA GPU that supports it); elsewhere it is refused, since emulated bfloat16 is slower than
float32. It is off by default and never used for the study's reported numbers: its values
differ from float32's by about 1e-2 relative, so some greedy decisions change, and it is
a different setting (a policy option, part of the evaluation's identity).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch

PRECISIONS = ("float32", "bfloat16")


def check_precision_name(precision: object) -> str:
    """The precision's name; ValueError naming a value other than :data:`PRECISIONS`."""
    if not isinstance(precision, str) or precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    return precision


def native_bfloat16(device: torch.device) -> bool:
    """Whether ``device`` does bfloat16 arithmetic natively (not emulated)."""
    if device.type == "cuda":
        return bool(torch.cuda.is_available() and torch.cuda.is_bf16_supported())
    if device.type == "cpu":
        supported = getattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", None)
        return bool(supported is not None and supported())
    return False


def check_precision(precision: object, device: torch.device) -> str:
    """:func:`check_precision_name`, and ValueError if ``bfloat16`` is asked for on a device
    without native support (naming the device and what this CPU offers)."""
    name = check_precision_name(precision)
    if name == "bfloat16" and not native_bfloat16(device):
        offers = (
            f" (CPU capability {torch.backends.cpu.get_cpu_capability()})"
            if device.type == "cpu"
            else ""
        )
        raise ValueError(
            f"precision 'bfloat16' needs native bfloat16 arithmetic, which "
            f"{device}{offers} lacks: use precision 'float32'"
        )
    return name


@contextlib.contextmanager
def forward_precision(precision: str, device: torch.device) -> Iterator[None]:
    """Within the block, forward passes on ``device`` run in ``precision``."""
    if precision == "float32":
        yield
        return
    with torch.autocast(device_type=device.type, dtype=torch.bfloat16):
        yield
