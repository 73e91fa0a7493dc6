"""Which library runs the small float32 matrix products of the networks' hot paths.

torch's CPU matrix products (``addmm``, ``mm``) go to MKL; its oneDNN library has its own
JIT-compiled kernels, reached through ``torch.ops.mkldnn._linear_pointwise`` (a linear
layer with its ReLU fused). On some hosts oneDNN is far faster at the shapes SARL runs
(100 or 500 rows, widths up to 200): on a 2-core AMD EPYC with AVX-512, MKL's single-thread
product ran at about 0.4x oneDNN's (``benchmarks/forward_variants.py``), while on an
AVX2 host the two were even.

Two modes (:func:`set_products`, or the environment variable ``SOCIALZOO_PRODUCTS``), which
give the same numbers:

* ``"aten"``: torch's own products (MKL), as plain PyTorch code runs them;
* ``"auto"`` (default): oneDNN for each product whose result it reproduces **bit for bit**
  on this host, and only where oneDNN is measurably faster here. The first call of each
  distinct product (operation, shapes, strides, thread count) computes it both ways and
  compares; a mismatch (e.g. a long inner dimension that the two libraries sum in different
  blocks, or a one-column output) keeps that product on aten for the process. So every
  number equals the ``"aten"`` mode's: the choice changes speed, never results, so it is
  not part of a run's identity.

Products on other devices or dtypes always run on aten. (oneDNN everywhere, unchecked, was
measured and not kept: it changes results in the last bits, and the SARL optimizer batch
was no faster, its transposed gradient products paying for copies.)
"""

from __future__ import annotations

import functools
import os
import time

import torch

MODES = ("aten", "auto")
ENV_VAR = "SOCIALZOO_PRODUCTS"
SPEEDUP_NEEDED = 1.15  # "auto" uses oneDNN only where the probe product runs this much faster

_mode: str | None = None
_verified: dict[tuple, bool] = {}


def check_mode(mode: object) -> str:
    """The mode's name; ValueError naming a value other than :data:`MODES`."""
    if not isinstance(mode, str) or mode not in MODES:
        raise ValueError(f"products must be one of {MODES}, got {mode!r}")
    return mode


def set_products(mode: str) -> None:
    """Use ``mode`` for this process's network products from now on."""
    global _mode
    _mode = check_mode(mode)


def products_mode() -> str:
    """The mode in use: :func:`set_products`'s, else ``$SOCIALZOO_PRODUCTS``, else auto."""
    global _mode
    if _mode is None:
        _mode = check_mode(os.environ.get(ENV_VAR, "auto"))
    return _mode


def _onednn_linear(x, weight, bias, relu):
    # a strided weight (a column slice, a transpose) is copied: oneDNN re-lays it out on
    # every call otherwise (about 1000x slower, measured)
    weight = weight if weight.is_contiguous() else weight.contiguous()
    return torch.ops.mkldnn._linear_pointwise(x, weight, bias, "relu" if relu else "none", [], "")


@functools.cache
def onednn_faster() -> bool:
    """Whether oneDNN's single-thread product beats aten's by :data:`SPEEDUP_NEEDED` on
    a SARL-sized product (500 x 100 by 100 x 200) on this host (timed once per process,
    on torch's current thread count)."""
    if not torch.backends.mkldnn.is_available():
        return False
    generator = torch.Generator().manual_seed(0)
    x = torch.randn(500, 100, generator=generator)
    w = torch.randn(200, 100, generator=generator)
    best = {"aten": float("inf"), "onednn": float("inf")}
    fns = {"aten": lambda: torch.mm(x, w.t()), "onednn": lambda: _onednn_linear(x, w, None, False)}
    with torch.no_grad():
        for fn in fns.values():
            fn()
        for _ in range(5):  # interleaved, best of 5
            for name, fn in fns.items():
                start = time.perf_counter()
                for _ in range(20):
                    fn()
                best[name] = min(best[name], time.perf_counter() - start)
    return best["aten"] >= SPEEDUP_NEEDED * best["onednn"]


def _layout(t: torch.Tensor) -> tuple:
    return t.shape, t.stride()


def _use_onednn(key: tuple, tensor: torch.Tensor, aten, onednn) -> bool:
    """Whether this product runs on oneDNN, decided once per ``key`` (``aten`` /
    ``onednn``: callables computing its result each way, without side effects): in "auto"
    mode where oneDNN is faster on this host and the two results are identical. (On the
    hot path: about a microsecond per call.) Under CPU autocast (the bfloat16 forward of
    :mod:`socialzoo.networks.precision`) every product stays on aten, which autocast
    casts: oneDNN's linear is not an autocast operator and would run in float32."""
    if (
        (_mode or products_mode()) == "aten"
        or not tensor.is_cpu
        or tensor.dtype is not torch.float32
        or torch.is_autocast_enabled("cpu")
    ):
        return False
    key = (*key, torch.get_num_threads())
    use = _verified.get(key)
    if use is None:
        try:
            use = onednn_faster() and torch.equal(aten(), onednn())
        except RuntimeError:  # a layout oneDNN refuses
            use = False
        _verified[key] = use = bool(use)
    return use


def linear(
    x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None = None, relu: bool = False
) -> torch.Tensor:
    """``x @ weight.T (+ bias)``, rectified if ``relu``: x [R, in], weight [out, in]."""

    def aten():
        out = torch.mm(x, weight.t()) if bias is None else torch.addmm(bias, x, weight.t())
        return out.clamp_min_(0) if relu else out

    def onednn():
        return _onednn_linear(x, weight, bias, relu)

    key = ("linear", _layout(x), _layout(weight), bias is None or _layout(bias), relu)
    if _use_onednn(key, x, aten, onednn):
        return onednn()
    return aten()


def mm(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """``a @ b`` for matrices a [R, k], b [k, C]."""

    def onednn():
        return _onednn_linear(a, b.t(), None, False)

    if _use_onednn(("mm", _layout(a), _layout(b)), a, lambda: torch.mm(a, b), onednn):
        return onednn()
    return torch.mm(a, b)


def addmm_(out: torch.Tensor, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """``out += a @ b`` in place (a gradient accumulation), returning ``out``."""

    def onednn():
        return _onednn_linear(a, b.t(), None, False)

    key = ("addmm_", _layout(out), _layout(a), _layout(b))
    # decided on copies: the accumulation itself happens once, below
    if _use_onednn(key, a, lambda: out.clone().addmm_(a, b), lambda: out.clone().add_(onednn())):
        return out.add_(onednn())
    return out.addmm_(a, b)
