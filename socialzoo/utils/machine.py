"""What the machine did meanwhile: CPU time stolen by the hypervisor, for honest timings.

On a shared virtual machine the host can take a large share of the CPU ("steal" time in
``/proc/stat``); wall-time figures taken then are slower than the code. Training runs
and benchmarks record the steal fraction over their measurement so that a figure can be
read against it. Outside Linux the figures are ``None``.
"""

from __future__ import annotations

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
