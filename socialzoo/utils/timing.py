"""The wall-clock record of a resumable run: ``timing.json`` beside its results.

A run that is cut off and resumed is finished by several processes; each adds a *segment*:
when it started and last wrote (UTC), its wall seconds, the CPU seconds its work used (the
processes that ran it; unlike the wall time, not counting time the job sat paused or
waited for a core), the units of work it did (trials, episodes) and the code that did
them (:func:`~socialzoo.utils.run_dirs.code_version`). The
record is rewritten atomically as the work advances, so a killed segment keeps the time it
spent up to its last write. It is kept out of the results themselves (``episodes.csv``,
``summary.json``): the same setting run twice gives the same results, never the same
timings.
"""

from __future__ import annotations

import json
import os
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from socialzoo.utils.io import write_json
from socialzoo.utils.run_dirs import code_version

TIMING_FILE = "timing.json"


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _segments(path: Path) -> list[dict]:
    """The segments of a ``timing.json`` (none when it is missing or unreadable)."""
    try:
        return list(json.loads(path.read_text())["segments"])
    except (OSError, ValueError, KeyError, TypeError):
        return []


def read_timing(run_dir: str | os.PathLike) -> dict[str, Any]:
    """The run's totals: ``wall_s`` (summed over segments), ``cpu_s`` (summed; ``None`` when
    a segment predates CPU records), ``units`` (the work they timed),
    ``segments``, ``started_utc`` (the first segment's start), ``finished_utc`` (the last
    write) and ``code_versions`` (of the segments, in order, repeats dropped); an empty
    dict for a run without a record (or an unreadable one)."""
    segments = _segments(Path(run_dir) / TIMING_FILE)
    if not segments:
        return {}
    try:
        cpu = [s.get("cpu_s") for s in segments]
        return {"wall_s": sum(float(s["wall_s"]) for s in segments),
                "cpu_s": None if None in cpu else sum(float(c) for c in cpu),
                "units": sum(int(s["units"]) for s in segments),
                "segments": len(segments),
                "started_utc": min(s["started_utc"] for s in segments),
                "finished_utc": max(s["finished_utc"] for s in segments),
                "code_versions": list(dict.fromkeys(str(s.get("code_version", ""))
                                                    for s in segments))}
    except (ValueError, KeyError, TypeError):  # a segment without its fields
        return {}


class RunTiming:
    """This process's segment of a run's ``timing.json``.

    ``RunTiming(run_dir, fresh)`` keeps the earlier segments unless ``fresh`` (a run that
    starts from nothing: a record left by a deleted run's results would not describe it);
    :meth:`advance` adds work done and rewrites the file.
    """

    def __init__(self, run_dir: str | os.PathLike, fresh: bool) -> None:
        self.path = Path(run_dir) / TIMING_FILE
        self.earlier = [] if fresh else _segments(self.path)
        self.started = _now()
        self.clock = time.perf_counter()
        self.units = 0
        self.cpu_s = 0.0
        self.code = code_version()

    def advance(self, units: int, cpu_s: float = 0.0) -> None:
        """Count ``units`` more of work done by this segment, which used ``cpu_s`` CPU
        seconds (in whichever process ran it), and write the record."""
        if units < 0:
            raise ValueError(f"units of work must be >= 0, got {units}")
        if not cpu_s >= 0.0:
            raise ValueError(f"CPU seconds must be >= 0, got {cpu_s}")
        self.units += units
        self.cpu_s += cpu_s
        segment = {"started_utc": self.started, "finished_utc": _now(),
                   "wall_s": round(time.perf_counter() - self.clock, 3),
                   "cpu_s": round(self.cpu_s, 3), "units": self.units,
                   "code_version": self.code}
        write_json(self.path, {"segments": [*self.earlier, segment]})
