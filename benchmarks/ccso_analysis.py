"""Where a robot's extra time and failures in CCSO come from: per trial, whether the CCSO
discs block the straight line from the robot's start to its goal, beside the same policy's
time to goal in CC on the same trial seed.

CCSO places three discs at random inside the CC circle (seeded per trial like the crowd),
so some trials leave the straight path free and others put a disc on it: a detour there
is geometry, not a policy defect. The script reads two ``evaluate.py`` run directories (the
same policy in CCSO and in CC, same crowd model and size, trial k seeded 1000 + k),
rebuilds each trial's disc layout from its seed, and prints time-to-goal ratios for the
trials whose straight path is blocked (a disc within its radius + the robot's radius of
the segment) and for those whose path is free, and every failed trial with its layout.

    python benchmarks/ccso_analysis.py RUN_CCSO RUN_CC [--json PATH]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

import socialzoo


def _rows(run_dir: Path) -> dict[int, dict[str, str]]:
    with open(run_dir / "episodes.csv", newline="") as f:
        return {int(r["trial"]): r for r in csv.DictReader(f)}


def segment_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance (m) of the points ``p`` [M, 2] to the segment a–b."""
    ab = b - a
    t = np.clip(((p - a) @ ab) / float(ab @ ab), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1)


def blocked_discs(seed: int, n_humans: int, human_model: str) -> tuple[list[int], np.ndarray]:
    """Indices of the discs on the robot's straight start–goal path in the CCSO trial
    seeded ``seed``, and every disc (x, y, r) [3, 3] in metres."""
    env = socialzoo.parallel_env(scenario="ccso", n_humans=n_humans, human_model=human_model)
    env.reset(seed=seed)
    core = env.core
    discs = core.obstacles[0].circles
    start, goal = core.robot_start[0], core.robot_goal[0]
    robot_radius = float(core.config.robot_radius)
    gap = segment_distance(start, goal, discs[:, :2]) - discs[:, 2] - robot_radius
    return [int(i) for i in np.flatnonzero(gap < 0.0)], discs


def analyse(ccso_dir: Path, cc_dir: Path) -> dict:
    """Per-trial comparison of the two runs (see the module docstring)."""
    ccso, cc = _rows(ccso_dir), _rows(cc_dir)
    first = next(iter(ccso.values()))
    if first["scenario"] != "ccso" or next(iter(cc.values()))["scenario"] != "cc":
        raise ValueError(f"need a CCSO run then a CC run, got {first['scenario']!r} and "
                         f"{next(iter(cc.values()))['scenario']!r}")
    n, model = int(first["n_humans"]), first["human_model"]
    ratios: dict[str, dict[str, list[float]]] = {
        kind: {"time_to_goal": [], "path_length": [], "average_speed": []}
        for kind in ("blocked", "free")}
    failures = []
    for trial, row in sorted(ccso.items()):
        hit, discs = blocked_discs(int(row["seed"]), n, model)
        kind = "blocked" if hit else "free"
        if row["outcome"] != "success":
            failures.append({"trial": trial, "outcome": row["outcome"], "path": kind,
                             "collision_obstacle": float(row["collision_obstacle"]),
                             "discs": np.round(discs, 2).tolist()})
        elif trial in cc and cc[trial]["outcome"] == "success":
            for metric, values in ratios[kind].items():
                values.append(float(row[metric]) / float(cc[trial][metric]))
    return {
        "ccso": str(ccso_dir), "cc": str(cc_dir), "n_humans": n, "human_model": model,
        "trials": len(ccso),
        **{kind: {"trials": len(r["time_to_goal"]),
                  **{f"{m}_ratio": float(np.mean(v)) if v else None for m, v in r.items()}}
           for kind, r in ratios.items()},
        "failures": failures,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ccso", type=Path, help="evaluate.py run directory in CCSO")
    parser.add_argument("cc", type=Path, help="the same policy's run directory in CC")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    result = analyse(args.ccso, args.cc)
    print(f"N = {result['n_humans']} {result['human_model']}, {result['trials']} trials; "
          f"CCSO / CC per trial seed (both successful):")
    for kind in ("blocked", "free"):
        r = result[kind]
        figures = ", ".join(f"{m[:-6]} {v:.3f}" for m, v in r.items()
                            if m != "trials" and v is not None)
        print(f"  straight path {kind}: {r['trials']} trials{': ' + figures if figures else ''}")
    for f in result["failures"]:
        print(f"  trial {f['trial']}: {f['outcome']}, path {f['path']}, discs {f['discs']}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
