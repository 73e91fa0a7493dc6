"""Test episodes one at a time against trials in lockstep (``evaluate.py batch_size=B``).

For each robot policy at 5 / 15 / 25 humans (CC, HSFM humans, robot visible, trials seeded
1000 + k, one thread) it plays the same ``--trials`` episodes serially (the ParallelEnv,
``run_episode``) and in lockstep (``run_lockstep``, B slots), alternating the two
``--repeats`` times so that a change of the shared host's load hits both, and reports the
best time per episode of each, their ratio, and how many episodes' rows are identical
(every one, for the baselines; for learned policies a batched forward may sum in another
float32 order). Writes JSON with the load average and the CPU time stolen by the
hypervisor.

    python benchmarks/lockstep_speed.py [--trials 16] [--batch-size 8] [--repeats 2]
        [--sizes 5 15 25] [--policies sarl lstm_rl_value lstm_rl cadrl bp ssp orca]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import torch

from socialzoo.experiments.evaluation import EvalSetting, build, run_episode
from socialzoo.experiments.lockstep import run_lockstep
from socialzoo.policies.learned import VALUE_NETWORKS
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.machine import StealMeter

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = {
    "sarl": "checkpoints/sarl_hs_hsfm_n5_s0/best.pt",
    "lstm_rl_value": "checkpoints/lstm_rl_value_hs_hsfm_n5_s0/best.pt",
    "lstm_rl": "checkpoints/lstm_rl_hs_hsfm_n5_s0/best.pt",
    "cadrl": "checkpoints/study_scale0.05/cadrl_hs_hsfm_n1_s0/best.pt",
}


def study_params(policy: str) -> dict:
    """The study's test options of a policy: the value policies' look-ahead queries the
    crowd's model (``conf/policy/*.yaml``)."""
    return {"predictor": "model"} if policy in VALUE_NETWORKS else {}


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def measure(policy: str, n_humans: int, trials: int, batch_size: int,
            repeats: int) -> dict:
    checkpoint = CHECKPOINTS.get(policy)
    setting = EvalSetting(policy=policy, trials=trials, policy_params=study_params(policy),
                          checkpoint=None if checkpoint is None else str(ROOT / checkpoint),
                          env={"scenario": "cc", "human_model": "hsfm", "n_humans": n_humans})
    env, serial_policy = build(setting)
    _, lockstep_policy = build(setting)
    seeds = [setting.seed_offset + k for k in range(trials)]
    run_episode(env, serial_policy, seeds[0])  # warm-up (numba, torch)
    run_lockstep(env.config, lockstep_policy, seeds[:1], batch_size)
    serial_s, lockstep_s = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        serial = [run_episode(env, serial_policy, s)[0] for s in seeds]
        t1 = time.perf_counter()
        lockstep = run_lockstep(env.config, lockstep_policy, seeds, batch_size)
        t2 = time.perf_counter()
        serial_s.append(t1 - t0)
        lockstep_s.append(t2 - t1)
    identical = sum(_same(a, b) for a, b in zip(serial, lockstep, strict=True))
    s_ms, l_ms = 1e3 * min(serial_s) / trials, 1e3 * min(lockstep_s) / trials
    return {"policy": policy, "n_humans": n_humans, "trials": trials,
            "batch_size": batch_size, "serial_ms_per_episode": s_ms,
            "lockstep_ms_per_episode": l_ms, "speedup": s_ms / l_ms,
            "identical_rows": identical,
            "success": sum(r["outcome"] == "success" for r in serial) / trials}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=16)
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 15, 25])
    parser.add_argument("--policies", nargs="+",
                        default=["sarl", "lstm_rl_value", "lstm_rl", "cadrl", "bp", "ssp", "orca"])
    parser.add_argument("--json", type=Path,
                        default=ROOT / "benchmarks/results/lockstep_speed.json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    steal = StealMeter()
    load_before = os.getloadavg()
    rows = []
    print(f"{'policy':<14}{'N':>3}{'serial ms':>11}{'lockstep ms':>13}{'speedup':>9}"
          f"{'identical':>11}")
    for n in args.sizes:
        for policy in args.policies:
            row = measure(policy, n, args.trials, args.batch_size, args.repeats)
            rows.append(row)
            print(f"{policy:<14}{n:>3}{row['serial_ms_per_episode']:>11.1f}"
                  f"{row['lockstep_ms_per_episode']:>13.1f}{row['speedup']:>9.2f}"
                  f"{row['identical_rows']:>6d}/{args.trials}", flush=True)
    result = {"benchmark": "lockstep_speed", "threads": 1, "machine": platform.machine(),
              "processor": platform.processor(), "cpu_count": os.cpu_count(),
              "torch": torch.__version__, "loadavg_before": load_before,
              "loadavg_after": os.getloadavg(), "steal_fraction": steal.fraction(),
              "rows": rows}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.json, json.dumps(result, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
