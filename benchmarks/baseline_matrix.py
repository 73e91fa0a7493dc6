"""Wall time of the study's full baseline test matrix, and the baselines' success rates.

3 baselines (BP, SSP, ORCA robot) x 2 scenarios (CC, PT) x 3 human models (ORCA, SFM,
HSFM) x 5 densities (5 ... 25 humans) x 100 trials = 9,000 episodes, robot visible,
trial k seeded 1000 + k, through :func:`socialzoo.experiments.evaluation.evaluate` with worker
processes. Results land in ``--out`` (resumable: a rerun finishes what is missing); the
timing and a success table go to ``benchmarks/results/baseline_matrix.json``.

    python benchmarks/baseline_matrix.py [--trials 100] [--workers 2] [--out results/baselines]
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
from pathlib import Path

from socialzoo.experiments.evaluation import EvalSetting, evaluate
from socialzoo.utils.io import atomic_write_text

POLICIES = ("bp", "ssp", "orca")
SCENARIOS = ("cc", "pt")
HUMAN_MODELS = ("orca", "sfm", "hsfm")
DENSITIES = (5, 10, 15, 20, 25)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="results/baselines")
    parser.add_argument("--json", default=str(Path(__file__).parent / "results"
                                             / "baseline_matrix.json"))
    args = parser.parse_args()

    start = time.perf_counter()
    table = []
    for policy, scenario, model, n in itertools.product(POLICIES, SCENARIOS, HUMAN_MODELS,
                                                        DENSITIES):
        setting = EvalSetting(policy, {"scenario": scenario, "human_model": model,
                                       "n_humans": n, "robot_visible": True},
                              trials=args.trials)
        run_dir = Path(args.out) / policy / f"{scenario}_{model}_n{n}"
        summary = evaluate(setting, run_dir, workers=args.workers, progress=False)
        m = summary["metrics"]
        table.append({"policy": policy, "scenario": scenario, "human_model": model,
                      "n_humans": n, "success": m["success"]["mean"],
                      "collision": m["collision"]["mean"], "timeout": m["timeout"]["mean"]})
        print(f"{policy:<5} {scenario} {model:<5} n={n:<3} success {m['success']['mean']:.2f}"
              f"  collision {m['collision']['mean']:.2f}  timeout {m['timeout']['mean']:.2f}",
              flush=True)
    wall = time.perf_counter() - start
    episodes = len(table) * args.trials
    print(f"{episodes} episodes in {wall:.0f} s ({episodes / wall:.1f} episodes/s, "
          f"{args.workers} workers)")
    out = Path(args.json)
    atomic_write_text(out, json.dumps({"episodes": episodes, "wall_seconds": wall,
                                       "workers": args.workers, "table": table}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
