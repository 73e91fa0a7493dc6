"""How study jobs should share the cores: one job alone against several at once.

A SARL training run is a learner (optimizer batches) and a collector process (training
episodes) that overlap; a test block is a set of independent evaluation processes. On a
machine with C cores this measures, with real code on the study's settings:

* **training**: short real runs of :class:`~socialzoo.rl.trainer.Trainer` (SARL, HS,
  HSFM humans, the reference batches per episode; a small imitation phase first, not
  timed), in each layout of ``--train-layouts`` (``JOBSxTHREADS``: ``1x1`` one run with a
  single-threaded learner, ``1x2`` one run whose learner uses two torch threads, ``2x1``
  two runs at once, ...). Reported: RL episodes per hour summed over the concurrent runs,
  and the full reference run's hours at that pace (10,000 RL episodes per run);
* **testing**: the study's SARL test episodes (CC, HSFM humans, 15 humans, robot visible)
  in ``--test-jobs`` concurrent evaluation processes of one thread each. Reported: test
  episodes per hour summed over the processes.

The throughput of each layout is what the study runner's defaults (``study.jobs``,
``study.cpus_per_job``) are set from. Layouts run one after another, each the same
work, so run it with no other job on the host (it records the load average before and
after, and the CPU time stolen by the hypervisor).

    python benchmarks/concurrency.py [--rl-episodes 20] [--train-layouts 1x1 1x2 2x1]
        [--test-episodes 20] [--test-jobs 1 2] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RL_EPISODES_PER_RUN = 10_000


def _train_slice(rl_episodes: int, threads: int, seed: int, queue) -> None:
    """One short real SARL run; puts its RL part's wall seconds on ``queue``."""
    from socialzoo.envs import EnvConfig
    from socialzoo.rl.trainer import ILSettings, RLSettings, Trainer, TrainSettings

    env = EnvConfig(scenario="hs", human_model="hsfm", n_humans=5, robot_visible=False,
                    reward_mode="lookahead", action_type="discrete", human_dt=0.0125)
    settings = TrainSettings(policy="sarl", env=env, seed=seed,
                             il=ILSettings(episodes=32, epochs=1),
                             train=RLSettings(episodes=rl_episodes, val_episodes=0,
                                              checkpoint_interval=10**9, threads=threads),
                             final_eval_episodes=0)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(settings, tmp, progress=False, tensorboard=False)
        trainer.run()
        t = trainer.timings
        queue.put(t["rl_wait"] + t["rl_update"] + t["rl_other"])


def _test_slice(episodes: int, queue) -> None:
    """``episodes`` study test episodes (seeds 1000 + k) of the shipped SARL policy at 15
    humans, one thread, as ``benchmarks/eval_speed.py`` runs them."""
    import torch
    from eval_speed import SEED_OFFSET, build_policy, run_episodes, test_env

    torch.set_num_threads(1)
    env = test_env(15)
    policy = build_policy("sarl", env)
    start = time.perf_counter()
    run_episodes(env, policy, [SEED_OFFSET + k for k in range(episodes)])
    queue.put(time.perf_counter() - start)


def _concurrently(target, jobs: int, args_of) -> tuple[float, list[float]]:
    """Run ``jobs`` processes of ``target`` at once: (wall seconds, each one's figure)."""
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    procs = [ctx.Process(target=target, args=(*args_of(j), queue)) for j in range(jobs)]
    start = time.perf_counter()
    for p in procs:
        p.start()
    figures = [queue.get() for _ in procs]
    for p in procs:
        p.join()
        if p.exitcode != 0:
            raise RuntimeError(f"a benchmark process exited with {p.exitcode}")
    return time.perf_counter() - start, figures


def parse_layout(text: str) -> tuple[int, int]:
    """``"JOBSxTHREADS"`` -> (jobs, threads); ValueError naming a bad layout."""
    try:
        jobs, threads = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"a layout is JOBSxTHREADS (e.g. 2x1), got {text!r}") from None
    if jobs < 1 or threads < 1:
        raise ValueError(f"a layout needs jobs and threads >= 1, got {text!r}")
    return jobs, threads


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rl-episodes", type=int, default=20)
    parser.add_argument("--train-layouts", nargs="*", default=["1x1", "1x2", "2x1"])
    parser.add_argument("--test-episodes", type=int, default=20)
    parser.add_argument("--test-jobs", nargs="*", type=int, default=[1, 2])
    parser.add_argument("--json", default=str(ROOT / "benchmarks/results/concurrency.json"))
    args = parser.parse_args()
    layouts = [parse_layout(t) for t in args.train_layouts]
    if min([args.rl_episodes, args.test_episodes, *args.test_jobs]) < 1:
        raise ValueError("episode counts and test jobs must be >= 1")
    from socialzoo.utils.io import atomic_write_text
    from socialzoo.utils.machine import StealMeter

    load_before, steal = os.getloadavg(), StealMeter()
    training, testing = {}, {}
    print(f"{'training layout':16s} {'wall s':>7s} {'s/episode (each)':>18s} "
          f"{'RL ep/h (all)':>14s} {'full runs/day':>13s}")
    for jobs, threads in layouts:
        wall, each = _concurrently(_train_slice, jobs,
                                   lambda j, t=threads: (args.rl_episodes, t, j))
        per_hour = sum(args.rl_episodes / s for s in each) * 3600
        row = {"jobs": jobs, "threads": threads, "wall_s": wall,
               "rl_s_per_episode": [s / args.rl_episodes for s in each],
               "rl_episodes_per_hour": per_hour,
               "full_runs_per_day": per_hour * 24 / RL_EPISODES_PER_RUN}
        training[f"{jobs}x{threads}"] = row
        print(f"{jobs}x{threads:<14d} {wall:7.1f} "
              f"{' '.join(f'{v:.3f}' for v in row['rl_s_per_episode']):>18s} "
              f"{per_hour:14.0f} {row['full_runs_per_day']:13.2f}")
    print(f"{'test jobs':16s} {'wall s':>7s} {'s/episode (each)':>18s} {'test ep/h (all)':>15s}")
    for jobs in args.test_jobs:
        wall, each = _concurrently(_test_slice, jobs, lambda j: (args.test_episodes,))
        per_hour = sum(args.test_episodes / s for s in each) * 3600
        testing[str(jobs)] = {"jobs": jobs, "wall_s": wall,
                              "s_per_episode": [s / args.test_episodes for s in each],
                              "test_episodes_per_hour": per_hour}
        print(f"{jobs:<16d} {wall:7.1f} "
              f"{' '.join(f'{s / args.test_episodes:.3f}' for s in each):>18s} "
              f"{per_hour:15.0f}")
    import torch

    payload = {
        "machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                    "torch": torch.__version__, "load_average_before": load_before,
                    "load_average_after": os.getloadavg(),
                    "cpu_steal_fraction": steal.fraction()},
        "settings": {"rl_episodes": args.rl_episodes, "test_episodes": args.test_episodes,
                     "train": "SARL, HS, HSFM, 5 humans, 100 batches of 100 per episode",
                     "test": "SARL (shipped HS-HSFM), CC, HSFM, 15 humans, robot visible"},
        "training": training, "testing": testing,
    }
    atomic_write_text(args.json, json.dumps(payload, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
