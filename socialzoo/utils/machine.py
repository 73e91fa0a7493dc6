"""What the machine did meanwhile (CPU time stolen by the hypervisor) and what it can do
(its single-thread matrix-product rate), for honest timings.

On a shared virtual machine the host can take a large share of the CPU ("steal" time in
``/proc/stat``); wall-time figures taken then are slower than the code. Training runs
and benchmarks record the steal fraction over their measurement so that a figure can be
read against it. Outside Linux the figures are ``None``.
"""

from __future__ import annotations

import time
from pathlib import Path

_STAT = Path("/proc/stat")


def cpu_ticks() -> dict[str, int] | None:
    """The machine's cumulative CPU ticks (all cores): ``busy``, ``idle``, ``steal``."""
    try:
        fields = _STAT.read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if fields[0] != "cpu" or len(fields) < 9:
        return None
    user, nice, system, idle, iowait, irq, softirq, steal = (int(v) for v in fields[1:9])
    return {"busy": user + nice + system + irq + softirq, "idle": idle + iowait,
            "steal": steal}


class StealMeter:
    """The fraction of CPU time stolen by the host since construction (or :meth:`reset`)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.start = cpu_ticks()

    def fraction(self) -> float | None:
        """Stolen / (busy + idle + stolen) ticks since the start; ``None`` if unknown."""
        end = cpu_ticks()
        if self.start is None or end is None:
            return None
        delta = {k: end[k] - self.start[k] for k in end}
        total = sum(delta.values())
        return delta["steal"] / total if total > 0 else 0.0


def gemm_rates(size: int = 1024, repeats: int = 5) -> dict[str, float]:
    """The host's float32 matrix-product rate (GFLOP/s) through each of torch's CPU
    libraries: ``"aten"`` (``torch.mm``: MKL or OpenBLAS) and, where torch has it,
    ``"onednn"`` (its JIT kernels, ``mkldnn._linear_pointwise``). Each is the best of
    ``repeats`` products of two ``size`` x ``size`` matrices on torch's current thread
    count (benchmarks set 1). The libraries differ by host: on a 2-core AMD EPYC with
    AVX-512 oneDNN ran about twice MKL's rate."""
    import torch

    if size < 1 or repeats < 1:
        raise ValueError(f"size and repeats must be >= 1, got {size!r}, {repeats!r}")
    a, b = torch.randn(size, size), torch.randn(size, size)
    out = torch.empty(size, size)
    fns = {"aten": lambda: torch.mm(a, b, out=out)}
    if torch.backends.mkldnn.is_available():
        fns["onednn"] = lambda: torch.ops.mkldnn._linear_pointwise(a, b, None, "none", [], "")
    rates = {}
    with torch.no_grad():
        for name, fn in fns.items():
            fn()  # warm up
            best = float("inf")
            for _ in range(repeats):
                start = time.perf_counter()
                fn()
                best = min(best, time.perf_counter() - start)
            rates[name] = 2.0 * size**3 / best / 1e9
    return rates


def gemm_gflops(size: int = 1024, repeats: int = 5) -> float:
    """The host's float32 matrix-product rate (GFLOP/s): the best of its libraries'
    (:func:`gemm_rates`).

    The ceiling a network forward or optimizer batch can reach here: benchmarks report
    their rates as ratios to it, which compare across hosts where minutes do not.
    """
    return max(gemm_rates(size, repeats).values())
