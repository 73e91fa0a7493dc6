"""Two written reports' episodes side by side: does a rerun of the study's tests give the
same episodes? Episodes are matched by setting (run dir) and trial; per policy it counts the
episodes whose outcome or length differ and the largest metric difference of the others."""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from socialzoo.experiments.study.tables import EPISODE_ARCHIVE, read_episode_archives


def compare_episodes(old: Sequence[Mapping[str, Any]], new: Sequence[Mapping[str, Any]]
                     ) -> list[dict[str, Any]]:
    """One row per policy: ``matched`` episodes (same run dir and trial in both),
    ``only_old`` / ``only_new``, ``outcome_differs`` (another outcome or step count) and
    ``max_metric_difference`` (the largest absolute difference of any metric over the
    matched episodes with the same outcome and length; NaN in both counts as equal)."""
    from socialzoo.metrics import METRIC_NAMES

    before = {(str(e["run_dir"]), int(e["trial"])): e for e in old}
    after = {(str(e["run_dir"]), int(e["trial"])): e for e in new}
    rows: dict[str, dict[str, Any]] = defaultdict(lambda: {
        "matched": 0, "only_old": 0, "only_new": 0, "outcome_differs": 0,
        "max_metric_difference": 0.0})
    for key in before.keys() - after.keys():
        rows[str(before[key]["policy"])]["only_old"] += 1
    for key, episode in after.items():
        row = rows[str(episode["policy"])]
        if key not in before:
            row["only_new"] += 1
            continue
        was = before[key]
        row["matched"] += 1
        if was["outcome"] != episode["outcome"] or was["steps"] != episode["steps"]:
            row["outcome_differs"] += 1
            continue
        for name in METRIC_NAMES:
            a, b = float(was[name]), float(episode[name])
            if math.isnan(a) and math.isnan(b):
                continue
            difference = abs(a - b) if not (math.isnan(a) or math.isnan(b)) else math.inf
            row["max_metric_difference"] = max(row["max_metric_difference"], difference)
    return [{"policy": policy, **rows[policy]} for policy in sorted(rows)]


def compare_reports(old: str | os.PathLike, new: str | os.PathLike) -> list[dict[str, Any]]:
    """:func:`compare_episodes` of two written reports' ``episodes/`` archives;
    FileNotFoundError when either has none."""
    episodes = []
    for folder in (Path(old), Path(new)):
        if not any((folder / EPISODE_ARCHIVE).glob("*.csv.gz")):
            raise FileNotFoundError(f"{folder} has no episode archives ({EPISODE_ARCHIVE}/"
                                    "*.csv.gz): compare needs two written reports")
        episodes.append(read_episode_archives(folder / EPISODE_ARCHIVE))
    return compare_episodes(*episodes)


def comparison_text(rows: Sequence[Mapping[str, Any]]) -> str:
    """The comparison as a Markdown table."""
    lines = ["| policy | matched | outcome or length differs | largest metric difference "
             "otherwise | only in the old | only in the new |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['policy']} | {r['matched']:,} | {r['outcome_differs']:,} | "
                     f"{r['max_metric_difference']:.2g} | {r['only_old']:,} | "
                     f"{r['only_new']:,} |")
    return "\n".join(lines) + "\n"
