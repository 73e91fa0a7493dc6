"""The test blocks' measured wall times, from the study table's timing columns.

A *block* is what one test job runs: the settings of one trained policy (or baseline) of
one kind (the main matrix, measurement noise, static obstacles, the unseen scenarios) at
one test commit. Its time is summed over its settings' ``timing.json`` records
(:mod:`socialzoo.utils.timing`) and spanned from the first start to the last write, so a
block cut off and resumed, or sharing the cores, says so in its numbers rather than in
hand-copied logs.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

from socialzoo.experiments.findings.pooling import UNSEEN, _float, _noise


def block_kind(row: Mapping[str, Any]) -> str:
    """The kind of test block a study-table row belongs to: "main", "noise", "obstacles",
    "unseen" or "other"."""
    scenario = str(row.get("scenario", ""))
    if _noise(row) > 0:
        return "noise"
    if scenario == "ccso":
        return "obstacles"
    if scenario in UNSEEN:
        return "unseen"
    return "main" if scenario in ("cc", "pt") else "other"


def _count(value: Any) -> int:
    """A table cell as a count (0 for an empty cell)."""
    number = _float(value)
    return int(number) if math.isfinite(number) else 0


def block_times(tests: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One entry per block with at least one timed setting: ``run``, ``kind``, ``commit``,
    ``settings``, ``timed_settings``, ``episodes``, ``timed_episodes``, ``wall_s`` (summed),
    ``cpu_s`` (summed; NaN unless every timed setting has it), ``started_utc``,
    ``finished_utc``; in order of their first start."""
    blocks: dict[tuple[str, str, str], list[Mapping]] = defaultdict(list)
    for row in tests:
        run = str(row.get("train_run") or row.get("policy", ""))
        blocks[(run, block_kind(row), str(row.get("study_commit") or ""))].append(row)
    out = []
    for (run, kind, commit), rows in blocks.items():
        timed = [r for r in rows if math.isfinite(_float(r.get("wall_s")))]
        if not timed:
            continue
        out.append({"run": run, "kind": kind, "commit": commit, "settings": len(rows),
                    "timed_settings": len(timed),
                    "episodes": sum(_count(r.get("episodes")) for r in rows),
                    "timed_episodes": sum(_count(r.get("timed_episodes")) for r in timed),
                    "wall_s": sum(_float(r["wall_s"]) for r in timed),
                    "cpu_s": sum(_float(r.get("cpu_s")) for r in timed),
                    "started_utc": min(str(r["started_utc"]) for r in timed),
                    "finished_utc": max(str(r["finished_utc"]) for r in timed)})
    return sorted(out, key=lambda b: (b["started_utc"], b["run"], b["kind"]))


def _span(started: str, finished: str) -> str:
    """"2026-12-22 15:09–16:02 UTC" (the day repeated when the span crosses midnight)."""
    day, start = started[:10], started[11:16]
    end = finished[11:16] if finished[:10] == day else f"{finished[:10]} {finished[11:16]}"
    return f"{day} {start}–{end} UTC"


def block_times_markdown(tests: Sequence[Mapping[str, Any]]) -> str:
    """The blocks of :func:`block_times` as a Markdown table (or a line saying there is
    none yet)."""
    blocks = block_times(tests)
    if not blocks:
        return ("No test setting here has a timing record yet: every block so far ran "
                "before `evaluate.py` wrote `timing.json`.\n")
    lines = ["| run | block | test commit | settings (timed) | episodes (timed) | "
             "wall time, summed | CPU time, summed | first start – last write |",
             "|---|---|---|---|---|---|---|---|"]
    for b in blocks:
        cpu = f"{b['cpu_s'] / 60:.1f} min" if math.isfinite(b["cpu_s"]) else "–"
        lines.append(
            f"| {b['run']} | {b['kind']} | {b['commit'] or 'not recorded'} | "
            f"{b['settings']} ({b['timed_settings']}) | "
            f"{b['episodes']:,} ({b['timed_episodes']:,}) | {b['wall_s'] / 60:.1f} min | "
            f"{cpu} | {_span(b['started_utc'], b['finished_utc'])} |")
    return "\n".join(lines) + "\n"
