"""Trained-policy evaluation against the host's compute floor (one thread).

For each robot policy (SARL, CADRL, both LSTM-RL readings, and the BP / SSP / ORCA
baselines) at 5 / 15 / 25 humans, on the study's test protocol (CC, HSFM humans, robot
visible, substep 0.01 s, trials seeded 1000 + k), it measures:

* ``gemm_gflops``: the host's single-thread float32 matrix-product rate (a 1024^3 matmul,
  best of several, through the faster of torch's MKL and oneDNN: both are in
  ``gemm_gflops_by_library``), the ceiling any network forward can reach on this host;
* ``forward_flops``: the FLOPs of one decision as actually executed (every matrix product
  torch runs while the policy picks one action, counted by
  :class:`torch.utils.flop_counter.FlopCounterMode`) and ``reference_flops``, the same
  decision through the literal network (``forward_reference`` where the network has one);
* ``forward_ms``: the wall time of the network forwards of one decision, measured inside
  whole test episodes (the network's ``forward`` is timed in place), and
  ``forward_gflops`` = ``forward_flops`` / that time;
* ``floor_ms``: the decision's compute kernels alone (its matrix products and fused LSTM
  layers, recorded and replayed back to back at their own shapes:
  :mod:`socialzoo.utils.kernel_floor`), the fastest the forward can be without changing
  its shapes; ``floor_gflops`` = ``forward_flops`` / that time, and ``floor_fraction`` =
  ``floor_ms`` / ``forward_ms``, the share of the forward its kernels take;
* ``episode_ms``: a whole test episode (reset to the end); ``overhead_fraction``: the
  share of it that is not the network forward (env, look-ahead crowd prediction, Python).

``--batch-size B`` (B > 1) adds, for each policy that can run trials in lockstep (the
value-based ones and the baselines: :func:`socialzoo.experiments.lockstep.supports_lockstep`),
a row with ``batch_size`` B measured as the study's tests run (``evaluate.py``'s
``batch_size``, 8 in the study's configs): B trials stepped together, each step's B x 81
candidates scored in one network pass. Its FLOPs are those of the whole block of trials
(counted in a pass of its own, which makes the same decisions), its forward time per
trial decision, its kernels those of one decision call with all B trials active. Serial
rows have ``batch_size`` 1.

Hosts differ (AVX2 vs AVX-512/AMX), so the figures to compare across hosts are the ratios
``forward_gflops / gemm_gflops`` and ``overhead_fraction``. Issue targets at 15 humans:
SARL / LSTM-RL forward >= 70 % of the GEMM rate, overhead <= 20 % of an episode.

    python benchmarks/eval_speed.py [--episodes 5] [--sizes 5 15 25]
        [--policies sarl cadrl lstm_rl_value lstm_rl bp ssp orca] [--batch-size 8]
        [--lockstep-trials 16] [--json PATH]

Writes ``benchmarks/results/eval_speed.json`` (atomically) with the load average and the
CPU time stolen by the hypervisor during the run.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode

from socialzoo.envs.parallel import SocialNavParallelEnv
from socialzoo.experiments.lockstep import run_lockstep, supports_lockstep
from socialzoo.policies import make_policy
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.kernel_floor import FLOP_FORMULAS, record_kernels, replay_seconds
from socialzoo.utils.machine import StealMeter, gemm_rates

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINTS = {
    "sarl": ROOT / "checkpoints/sarl_hs_hsfm_n5_s0/best.pt",
    "lstm_rl_value": ROOT / "checkpoints/lstm_rl_value_hs_hsfm_n5_s0/best.pt",
    "lstm_rl": ROOT / "checkpoints/lstm_rl_hs_hsfm_n5_s0/best.pt",
    "cadrl": ROOT / "checkpoints/study_scale0.05/cadrl_hs_hsfm_n1_s0/best.pt",
}
POLICIES = ("sarl", "cadrl", "lstm_rl_value", "lstm_rl", "bp", "ssp", "orca")
SIZES = (5, 15, 25)
SEED_OFFSET = 1000


def test_env(n_humans: int) -> SocialNavParallelEnv:
    """The study's test setting: CC, HSFM humans, robot visible, substep 0.01 s."""
    return SocialNavParallelEnv(scenario="cc", human_model="hsfm", n_humans=n_humans,
                                robot_visible=True)


def build_policy(name: str, env: SocialNavParallelEnv):
    options = {"checkpoint": str(CHECKPOINTS[name])} if name in CHECKPOINTS else {}
    if name in ("sarl", "cadrl", "lstm_rl_value"):
        options["predictor"] = "model"  # the study's test runs query the crowd's model
    policy = make_policy(name, **options)
    if hasattr(policy, "bind"):
        policy.bind(env.core)
    policy.reset(env.config)
    return policy


class ForwardTimer:
    """Times every call of a module's ``forward`` in place (seconds, call count)."""

    def __init__(self, module: torch.nn.Module) -> None:
        self.module = module
        self.seconds = 0.0
        self.calls = 0
        self._forward = module.forward

        def timed(*args, **kwargs):
            start = time.perf_counter()
            out = self._forward(*args, **kwargs)
            self.seconds += time.perf_counter() - start
            self.calls += 1
            return out

        module.forward = timed

    def restore(self) -> None:
        self.module.forward = self._forward


def decision_flops(policy, observation: np.ndarray, literal: bool = False) -> int:
    """FLOPs torch executes while ``policy`` picks one action (``literal``: with the
    network's textbook ``forward_reference`` in place of its fast ``forward``)."""
    network = getattr(policy, "network", None)
    swapped = literal and network is not None and hasattr(network, "forward_reference")
    if swapped:
        fast = network.forward
        network.forward = network.forward_reference
    try:
        counter = FlopCounterMode(display=False, custom_mapping=FLOP_FORMULAS)
        with counter:
            policy.act(observation)
        return int(counter.get_total_flops())
    finally:
        if swapped:
            network.forward = fast


def run_episodes(env, policy, seeds: list[int]) -> tuple[int, float, list[str]]:
    """Run one test episode per seed: (decisions, seconds, outcomes)."""
    decisions, seconds, outcomes = 0, 0.0, []
    for seed in seeds:
        start = time.perf_counter()
        obs, _ = env.reset(seed=seed)
        policy.reset(env.config, seed=seed)
        info = {}
        while env.agents:
            obs, _, _, _, infos = env.step({"robot": policy.act(obs["robot"])})
            info = infos["robot"]
            decisions += 1
        seconds += time.perf_counter() - start
        outcomes.append(info.get("outcome"))
    return decisions, seconds, outcomes


def measure(name: str, n_humans: int, episodes: int) -> dict:
    env = test_env(n_humans)
    policy = build_policy(name, env)
    network = getattr(policy, "network", None)
    # warm-up first: numba compilation, caches, the product routing's one-time checks
    # (which would otherwise be counted as the decision's FLOPs)
    run_episodes(env, policy, [0])
    obs, _ = env.reset(seed=SEED_OFFSET)
    policy.reset(env.config, seed=SEED_OFFSET)
    flops = decision_flops(policy, obs["robot"])
    reference = decision_flops(policy, obs["robot"], literal=True)
    floor_s = replay_seconds(record_kernels(lambda: policy.act(obs["robot"])), repeats=50)
    timer = ForwardTimer(network) if isinstance(network, torch.nn.Module) else None
    decisions, episode_s, outcomes = run_episodes(
        env, policy, [SEED_OFFSET + k for k in range(episodes)])
    forward_s = timer.seconds if timer is not None else 0.0
    if timer is not None:
        timer.restore()
    forward_ms = 1e3 * forward_s / decisions if decisions else float("nan")
    row = {"policy": name, "n_humans": n_humans, "episodes": episodes,
           "decisions": decisions, "forward_flops": flops, "reference_flops": reference,
           "forward_ms": forward_ms,
           "forward_gflops": (flops / (forward_ms / 1e3) / 1e9
                              if flops and forward_s > 0 else None),
           "floor_ms": 1e3 * floor_s if floor_s else None,
           "floor_gflops": flops / floor_s / 1e9 if flops and floor_s else None,
           "floor_fraction": (floor_s / (forward_s / decisions)
                              if floor_s and forward_s > 0 else None),
           "episode_ms": 1e3 * episode_s / episodes,
           "decision_ms": 1e3 * episode_s / decisions,
           "overhead_fraction": 1.0 - forward_s / episode_s,
           "success": sum(o == "success" for o in outcomes) / episodes, "batch_size": 1}
    return row


def measure_lockstep(name: str, n_humans: int, trials: int, batch_size: int) -> dict | None:
    """The row of ``trials`` test trials run ``batch_size`` at a time in lockstep; None for a
    policy that cannot run so."""
    env = test_env(n_humans)
    policy = build_policy(name, env)
    if supports_lockstep(env.config, policy):
        return None
    config, network = env.config, getattr(policy, "network", None)
    seeds = [SEED_OFFSET + k for k in range(trials)]
    run_lockstep(config, policy, list(range(trials)), batch_size)  # warm-up, other seeds
    counter = FlopCounterMode(display=False, custom_mapping=FLOP_FORMULAS)
    with counter:
        counted = run_lockstep(config, policy, seeds, batch_size)
    flops = int(counter.get_total_flops())
    first: dict = {}
    act_batch = policy.act_batch

    def recording(robot, humans, **kwargs):  # the kernels of the first, full-batch call
        if not first:
            first["calls"] = record_kernels(lambda: act_batch(robot, humans, **kwargs))
            first["trials"] = len(robot)
        return act_batch(robot, humans, **kwargs)

    policy.act_batch = recording
    run_lockstep(config, policy, seeds[:batch_size], batch_size)
    policy.act_batch = act_batch
    floor_s = replay_seconds(first["calls"], repeats=50) / first["trials"] if flops else None
    timer = ForwardTimer(network) if isinstance(network, torch.nn.Module) else None
    start = time.perf_counter()
    rows = run_lockstep(config, policy, seeds, batch_size)
    episode_s = time.perf_counter() - start
    forward_s = timer.seconds if timer is not None else 0.0
    if timer is not None:
        timer.restore()
    if [r["steps"] for r in rows] != [r["steps"] for r in counted]:
        raise RuntimeError(f"{name}: the counted and the timed lockstep passes differ")
    decisions = sum(r["steps"] for r in rows)
    return {"policy": name, "n_humans": n_humans, "episodes": trials, "decisions": decisions,
            "batch_size": batch_size,
            "forward_flops": flops // decisions if flops else 0,
            "reference_flops": None,
            "forward_ms": 1e3 * forward_s / decisions,
            "forward_gflops": flops / forward_s / 1e9 if flops and forward_s > 0 else None,
            "floor_ms": 1e3 * floor_s if floor_s else None,
            "floor_gflops": flops / decisions / floor_s / 1e9 if floor_s else None,
            "floor_fraction": (floor_s * decisions / forward_s
                               if floor_s and forward_s > 0 else None),
            "episode_ms": 1e3 * episode_s / trials,
            "decision_ms": 1e3 * episode_s / decisions,
            "overhead_fraction": 1.0 - forward_s / episode_s,
            "success": sum(r["outcome"] == "success" for r in rows) / trials}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--policies", nargs="+", default=list(POLICIES), choices=POLICIES)
    parser.add_argument("--batch-size", type=int, default=1,
                        help="also measure trials in lockstep, this many at a time (> 1)")
    parser.add_argument("--lockstep-trials", type=int, default=16,
                        help="trials per lockstep cell")
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/eval_speed.json")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.batch_size < 1 or args.lockstep_trials < args.batch_size:
        parser.error(f"--batch-size must be >= 1 and --lockstep-trials at least it, got "
                     f"{args.batch_size} and {args.lockstep_trials}")
    torch.set_num_threads(1)
    steal = StealMeter()
    load_before = os.getloadavg()
    rows = []
    print(f"{'policy':<14}{'N':>3}{'B':>3}{'GEMM':>8}{'fwd GF/s':>10}{'ratio':>7}{'MFLOP':>8}"
          f"{'ref MFLOP':>10}{'fwd ms':>8}{'floor ms':>9}{'ep ms':>9}{'overhead':>9}")
    for n in args.sizes:
        for name in args.policies:
            cells = [functools.partial(measure, name, n, args.episodes)]
            if args.batch_size > 1:
                cells.append(functools.partial(measure_lockstep, name, n,
                                               args.lockstep_trials, args.batch_size))
            for cell in cells:
                rates = gemm_rates()  # beside each cell: load changes during the run
                gemm = max(rates.values())
                measured = cell()
                if measured is None:  # no lockstep for this policy
                    continue
                row = {**measured, "gemm_gflops": gemm, "gemm_gflops_by_library": rates}
                rate = row["forward_gflops"]
                row["forward_to_gemm"] = rate / gemm if rate else None
                rows.append(row)
                print(f"{name:<14}{n:>3}{row['batch_size']:>3}{gemm:>8.1f}"
                      f"{(rate or 0):>10.1f}{(row['forward_to_gemm'] or 0):>7.2f}"
                      f"{row['forward_flops'] / 1e6:>8.2f}"
                      f"{(row['reference_flops'] or 0) / 1e6:>10.2f}"
                      f"{row['forward_ms']:>8.3f}{(row['floor_ms'] or 0):>9.3f}"
                      f"{row['episode_ms']:>9.1f}"
                      f"{row['overhead_fraction']:>9.2f}", flush=True)
    result = {"benchmark": "eval_speed", "threads": 1, "episodes": args.episodes,
              "batch_size": args.batch_size, "lockstep_trials": args.lockstep_trials,
              "machine": platform.machine(), "processor": platform.processor(),
              "cpu_count": os.cpu_count(), "torch": torch.__version__,
              "loadavg_before": load_before, "loadavg_after": os.getloadavg(),
              "steal_fraction": steal.fraction(), "rows": rows}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.json, json.dumps(result, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
