"""What a network pass costs in its matrix products alone, at their own shapes.

A single-thread large-GEMM rate (:func:`socialzoo.utils.machine.gemm_gflops`) is the host's
ceiling, yet a policy's passes run many small products (100 or 500 rows, widths of at
most a few hundred) that the BLAS library executes well below that ceiling. This module
measures the floor a given pass can reach without changing its shapes:

* :func:`record_kernels` runs a function once and records every compute kernel torch
  executes (matrix products: ``mm``, ``addmm``, ``bmm``, ``addmv`` and their in-place
  forms, ``linear`` and ``matmul`` where torch runs them whole, oneDNN's linear layer
  (:mod:`socialzoo.networks.products`); the fused LSTM), with each argument's shape and
  strides;
* :func:`replay_seconds` replays the recorded kernels back to back on fresh random
  tensors of the same shapes and strides (transposed views stay transposed) and returns
  the best wall time of one replay.

The replay is what the pass would cost if everything besides its kernels (elementwise
passes, softmax, allocation, Python) were free: a pass's time over it is the share its
framework overhead and memory-bound steps add, and its FLOPs over it the rate its shapes
allow. ``benchmarks/eval_speed.py`` and ``benchmarks/train_speed.py`` report both.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from torch.utils._python_dispatch import TorchDispatchMode

_aten = torch.ops.aten
KERNELS = frozenset({
    _aten.mm.default, _aten.addmm.default, _aten.addmm_.default, _aten.bmm.default,
    _aten.baddbmm.default, _aten.addmv.default, _aten.addmv_.default, _aten.mv.default,
    _aten.linear.default, _aten.matmul.default,  # seen whole under no_grad / inference
    _aten.lstm.input, _aten.mkldnn_rnn_layer.default,
})
if hasattr(torch.ops.mkldnn, "_linear_pointwise"):
    KERNELS = KERNELS | {torch.ops.mkldnn._linear_pointwise.default}


def _lstm_layer_flops(input_shape, w_ih_shape, w_hh_shape, *args, out_shape=None,
                      **kwargs) -> int:
    """One fused LSTM layer (``aten.mkldnn_rnn_layer``): input [T, B, I] (or [B, T, I])
    through 4H x I and 4H x H gate products."""
    steps_batch = input_shape[0] * input_shape[1]
    return 2 * steps_batch * (w_ih_shape[0] * w_ih_shape[1] + w_hh_shape[0] * w_hh_shape[1])


def _onednn_linear_flops(x_shape, w_shape, *args, out_shape=None, **kwargs) -> int:
    """oneDNN's linear layer (``mkldnn._linear_pointwise``): x [..., in] by weight [out, in]."""
    rows = 1
    for size in x_shape[:-1]:
        rows *= size
    return 2 * rows * w_shape[0] * w_shape[1]


#: FLOP formulas for the kernels torch's :class:`~torch.utils.flop_counter.FlopCounterMode`
#: does not know (pass as its ``custom_mapping``)
FLOP_FORMULAS = {torch.ops.aten.mkldnn_rnn_layer: _lstm_layer_flops}
if hasattr(torch.ops.mkldnn, "_linear_pointwise"):
    FLOP_FORMULAS[torch.ops.mkldnn._linear_pointwise] = _onednn_linear_flops


@dataclass(frozen=True)
class TensorSpec:
    """The layout of one recorded tensor argument."""

    shape: tuple[int, ...]
    stride: tuple[int, ...]
    dtype: torch.dtype

    def fresh(self, generator: torch.Generator) -> torch.Tensor:
        """A new tensor of this layout, filled with standard normal values."""
        out = torch.empty_strided(self.shape, self.stride, dtype=self.dtype)
        if out.is_floating_point():
            out.normal_(generator=generator)
        return out


@dataclass(frozen=True)
class KernelCall:
    """One recorded kernel: the operator and its arguments (tensors as their layouts)."""

    op: Any
    args: tuple[Any, ...]
    kwargs: dict[str, Any]

    @property
    def name(self) -> str:
        return str(self.op.name()) if hasattr(self.op, "name") else str(self.op)


def _spec(value: Any) -> Any:
    if isinstance(value, torch.Tensor):
        return TensorSpec(tuple(value.shape), tuple(value.stride()), value.dtype)
    if isinstance(value, (list, tuple)):
        return type(value)(_spec(v) for v in value)
    return value


def _materialise(value: Any, generator: torch.Generator) -> Any:
    if isinstance(value, TensorSpec):
        return value.fresh(generator)
    if isinstance(value, (list, tuple)):
        return type(value)(_materialise(v, generator) for v in value)
    return value


class _Recorder(TorchDispatchMode):
    def __init__(self) -> None:
        super().__init__()
        self.calls: list[KernelCall] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        if func in KERNELS:
            self.calls.append(KernelCall(func, _spec(tuple(args)),
                                         {k: _spec(v) for k, v in kwargs.items()}))
        return func(*args, **kwargs)


def record_kernels(fn: Callable[[], Any]) -> list[KernelCall]:
    """The compute kernels ``fn()`` executes, in order (``fn`` runs once)."""
    recorder = _Recorder()
    with recorder:
        fn()
    return recorder.calls


def replay_seconds(calls: list[KernelCall], repeats: int = 20, seed: int = 0) -> float:
    """Best wall seconds, over ``repeats`` replays after one warm-up, of the recorded
    kernels run back to back on fresh tensors of their layouts (0.0 for no kernels)."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    if not calls:
        return 0.0
    generator = torch.Generator().manual_seed(seed)
    prepared = [(c.op, _materialise(c.args, generator), _materialise(c.kwargs, generator))
                for c in calls]

    def run() -> None:
        for op, args, kwargs in prepared:
            op(*args, **kwargs)

    with torch.no_grad():
        run()
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            run()
            best = min(best, time.perf_counter() - start)
    return best
