"""The obstacle-aware robot's acceptance runs (issue 17), from scratch, with their evidence.

* the shipped SARL-HS-HSFM (``checkpoints/sarl_hs_hsfm_n5_s0``) in CCSO and in CC, HSFM
  humans, 5 / 15 / 25 humans, robot visible, trial k seeded 1000 + k (the study's protocol);
* the ORCA robot in CCSO among ORCA, SFM and HSFM crowds at the same densities.

Each setting is one ``evaluate.py`` run under ``--work``; its ``episodes.csv`` is archived
(gzip) under ``--out/episodes/`` and ``--out/results.json`` is computed from those archives
alone (:func:`summarise`): success, collisions split by what was hit, time to goal, and per
SARL density the CCSO / CC pairing of :mod:`ccso_analysis` (time ratio, paths blocked by a
disc, failed trials). ``tests/test_ccso_results.py`` recomputes the JSON from the archives.

    python benchmarks/ccso_check.py --out docs/obstacles [--trials 100] [--workers 1]
"""

from __future__ import annotations

import argparse
import csv
import gzip
import io
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SARL = "checkpoints/sarl_hs_hsfm_n5_s0/best.pt"
DENSITIES = (5, 15, 25)
ORCA_CROWDS = ("orca", "sfm", "hsfm")


def settings() -> list[tuple[str, list[str]]]:
    """(name, evaluate.py overrides) of every run."""
    runs = []
    for n in DENSITIES:
        for scenario in ("ccso", "cc"):
            runs.append((f"sarl_{scenario}_hsfm_n{n}",
                         ["policy=sarl", f"checkpoint={SARL}", f"scenario={scenario}",
                          "human_model=hsfm", f"n_humans={n}"]))
    for model in ORCA_CROWDS:
        for n in DENSITIES:
            runs.append((f"orca_ccso_{model}_n{n}",
                         ["policy=orca", "scenario=ccso", f"human_model={model}",
                          f"n_humans={n}"]))
    return runs


def read_archive(path: Path) -> list[dict[str, str]]:
    with gzip.open(path, "rt", newline="") as handle:
        return list(csv.DictReader(handle))


def _mean(values: list[float]) -> float | None:
    finite = [v for v in values if math.isfinite(v)]
    return round(sum(finite) / len(finite), 6) if finite else None


def setting_summary(rows: list[dict[str, str]]) -> dict:
    """Outcome counts and the success-only time to goal (s) of one setting's episodes."""
    count = {key: sum(int(float(r[key])) for r in rows)
             for key in ("success", "collision", "timeout", "collision_human",
                         "collision_obstacle")}
    time = [float(r["time_to_goal"]) for r in rows if float(r["success"]) == 1.0]
    return {"trials": len(rows), **count, "success_rate": round(count["success"] / len(rows), 4),
            "time_to_goal": _mean(time)}


def pairing(ccso: list[dict[str, str]], cc: list[dict[str, str]]) -> dict:
    """CCSO against CC on the same trial seeds: the time ratio over trials successful in
    both, and the failed CCSO trials with their outcome."""
    by_trial = {int(r["trial"]): r for r in cc}
    ratios = [float(r["time_to_goal"]) / float(by_trial[int(r["trial"])]["time_to_goal"])
              for r in ccso if float(r["success"]) == 1.0 and int(r["trial"]) in by_trial
              and float(by_trial[int(r["trial"])]["success"]) == 1.0]
    failed = [{"trial": int(r["trial"]), "outcome": r["outcome"]} for r in ccso
              if float(r["success"]) != 1.0]
    return {"paired_trials": len(ratios), "time_ratio": _mean(ratios), "failed": failed}


def summarise(episodes: Path) -> dict:
    """results.json's content, from the archives in ``episodes`` alone."""
    data = {name: read_archive(episodes / f"{name}.csv.gz") for name, _ in settings()}
    out = {"settings": {name: setting_summary(rows) for name, rows in data.items()},
           "sarl_ccso_vs_cc": {f"n{n}": pairing(data[f"sarl_ccso_hsfm_n{n}"],
                                                data[f"sarl_cc_hsfm_n{n}"])
                               for n in DENSITIES}}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "obstacles")
    parser.add_argument("--work", type=Path, default=ROOT / "results" / "ccso_check")
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    episodes = args.out / "episodes"
    episodes.mkdir(parents=True, exist_ok=True)
    for name, overrides in settings():
        run_dir = args.work / name
        cmd = [sys.executable, str(ROOT / "evaluate.py"), *overrides, f"trials={args.trials}",
               f"workers={args.workers}", "progress=false", f"hydra.run.dir={run_dir}"]
        print(" ".join(cmd[1:]), flush=True)
        subprocess.run(cmd, check=True, cwd=ROOT)
        buffer = io.BytesIO()
        with gzip.GzipFile(fileobj=buffer, mode="wb", mtime=0) as handle:
            handle.write((run_dir / "episodes.csv").read_bytes())
        (episodes / f"{name}.csv.gz").write_bytes(buffer.getvalue())
        shutil.copyfile(run_dir / "config.yaml", episodes / f"{name}.config.yaml")
    results = summarise(episodes)
    (args.out / "results.json").write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    for name, row in results["settings"].items():
        print(f"{name:24s} success {row['success_rate']:.2f}  obstacle collisions "
              f"{row['collision_obstacle']}  time {row['time_to_goal']}")
    for n, pair in results["sarl_ccso_vs_cc"].items():
        print(f"SARL {n}: CCSO/CC time {pair['time_ratio']} over {pair['paired_trials']} "
              f"trials; failed {pair['failed']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
