"""Training speed of the value-based learners at the reference settings.

For each policy (CADRL with 1 human, SARL with 5; HS scenario, HSFM humans, the training
substep 0.0125 s, the robot invisible), after a warm-up:

* **updates**: optimizer batches per second of the learner's hot loop (batch 100 drawn
  from a memory of real demonstration states, value loss and its gradient — hand-written
  for SARL, :mod:`socialzoo.rl.fused` —, momentum SGD, denormals flushed), the same loop
  with autograd's gradient instead of the hand-written one (column "autograd"), and a
  textbook PyTorch loop (the literal SARL forward, autograd, ``torch.optim.SGD``, one
  memory sample per batch: column "plain"); on hosts with native bfloat16 also the
  autograd loop with the forward's products in bfloat16 under CPU autocast (column
  "bfloat16": a lever measured, not shipped: training runs in float32);
* **rate**: the batch's FLOPs (forward and backward matrix products as executed, counted
  by :class:`torch.utils.flop_counter.FlopCounterMode`), its achieved GFLOP/s and that as
  a fraction of the host's single-thread float32 GEMM rate (measured beside it: the
  ratio compares across hosts, the milliseconds do not);
* **floor**: the batch's matrix products alone, replayed back to back at their own shapes
  (:mod:`socialzoo.utils.kernel_floor`): the fastest the batch can be without changing its
  shapes, its rate as a fraction of the GEMM rate, and the share of the batch they take;
* **collection**: training episodes per second of the look-ahead collector at ε = 0.1 (the
  greedy-heavy end of the schedule, the costliest), split into simulation (env steps and
  the model's one-step human prediction), action selection (rewards, joint states, the
  value-network forward) and the rest;
* **demonstrations**: imitation episodes per second (32 stepped together).

From these it extrapolates the full reference schedule (3,000 IL episodes, 50 IL epochs
over a full memory of 100,000, 10,000 RL episodes of 100 batches, with the collector
process overlapping collection and updates, ``policy_lag=1``): the RL part takes
max(updates, collection) per episode; it also reports the inline (no overlap) figure.
``--slice N`` additionally runs N real RL episodes of ``Trainer`` (process collector) and
reports their measured wall time per episode.

Prints a table and writes ``benchmarks/results/train_speed.json`` (atomically).

    python benchmarks/train_speed.py [--updates 300] [--episodes 6] [--slice 0]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import tempfile
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torch.utils.flop_counter import FlopCounterMode

from socialzoo.envs import EnvConfig
from socialzoo.networks.checkpoint import build_network
from socialzoo.networks.numerics import flush_denormals
from socialzoo.networks.precision import native_bfloat16
from socialzoo.policies.lookahead import HumanPredictor, LookaheadPlanner
from socialzoo.rl.episodes import discounted_returns, exploration_rng, run_demonstrations
from socialzoo.rl.lookahead import LookaheadActor
from socialzoo.rl.loss import ValueLoss
from socialzoo.rl.memory import ValueMemory
from socialzoo.rl.optim import FlatSGD
from socialzoo.utils.io import atomic_write_text
from socialzoo.utils.kernel_floor import FLOP_FORMULAS, record_kernels, replay_seconds
from socialzoo.utils.machine import StealMeter, gemm_rates

POLICIES = {"cadrl": 1, "sarl": 5, "lstm_rl_value": 5}  # value-based: the look-ahead trainer
ACTOR_CRITIC = {"lstm_rl": 5}
BATCH, BATCHES, RL_EPISODES, IL_EPISODES, IL_EPOCHS, CAPACITY = 100, 100, 10_000, 3000, 50, 100_000


def train_env(n_humans: int) -> EnvConfig:
    return EnvConfig(scenario="hs", human_model="hsfm", n_humans=n_humans, robot_visible=False,
                     reward_mode="lookahead", action_type="discrete", human_dt=0.0125)


UPDATE_MODES = ("learner", "autograd", "plain", "bfloat16")


def value_memory(policy: str, demos) -> ValueMemory:
    """A value memory of the demonstrations' states and discounted returns."""
    cfg = train_env(POLICIES[policy])
    memory = ValueMemory(CAPACITY, generator=torch.Generator().manual_seed(0))
    for ep in demos:
        values = torch.as_tensor(discounted_returns(ep.rewards, cfg.discount),
                                 dtype=torch.float32)[:, None]
        memory.extend(TensorDict({"state": ep.states, "value": values}, [ep.steps]))
    return memory


def batch_flops(policy: str, demos) -> tuple[int, float]:
    """(FLOPs, kernel-floor seconds) of one optimizer batch of the learner's loop: the
    matrix products of the forward and the backward pass as executed, and those products
    alone replayed at their own shapes (:mod:`socialzoo.utils.kernel_floor`)."""
    torch.manual_seed(0)
    net = build_network({"kind": policy, "dims": {}})
    loss = ValueLoss(net, train_env(POLICIES[policy]).discount)
    data = value_memory(policy, demos).sample(1, BATCH)
    state, value = data["state"][0], data["value"][0]
    with flush_denormals():
        loss.loss_and_grad(state, value)  # creates the .grad buffers
        with FlopCounterMode(display=False, custom_mapping=FLOP_FORMULAS) as counter:
            loss.loss_and_grad(state, value)
        floor_s = replay_seconds(record_kernels(lambda: loss.loss_and_grad(state, value)),
                                 repeats=100)
    return int(counter.get_total_flops()), floor_s


def bench_updates(policy: str, demos, n_updates: int,
                  mode: str = "learner") -> tuple[float, float]:
    """(wall, CPU) seconds per optimizer batch, each the best of 3 repeats, of the
    learner's loop (``mode="learner"``), the same loop with autograd's gradient
    (``"autograd"``), the learner's loop with ``train.precision="bfloat16"``
    (``"bfloat16"``: autograd under autocast) or a textbook loop
    (``"plain"``). The CPU time is the thread's own
    (``time.thread_time``): other processes sharing the cores do not inflate it."""
    if mode not in UPDATE_MODES:
        raise ValueError(f"mode must be one of {UPDATE_MODES}, got {mode!r}")
    plain = mode == "plain"
    cfg = train_env(POLICIES[policy])
    torch.manual_seed(0)
    net = build_network({"kind": policy, "dims": {}})
    loss = ValueLoss(net, cfg.discount,
                     precision="bfloat16" if mode == "bfloat16" else "float32")
    memory = value_memory(policy, demos)
    if plain:  # the textbook loop: literal forward, torch.optim.SGD, a fresh batch each time
        forward = getattr(net, "forward_reference", net.forward)
        sgd = torch.optim.SGD(net.parameters(), lr=0.001, momentum=0.9)

        def run(n):
            for _ in range(n):
                data = memory.sample(1, BATCH)
                sgd.zero_grad()
                torch.nn.functional.mse_loss(forward(data["state"][0]),
                                             data["value"][0]).backward()
                sgd.step()
    else:
        opt = FlatSGD(net, 0.001, 0.9)
        step = loss.loss_and_grad
        if mode == "autograd":
            def step(state, value):
                loss.value_loss(state, value).backward()

        def run(n):
            data = memory.sample(n, BATCH)
            states, values = data["state"], data["value"]
            for i in range(n):
                opt.zero_grad()
                step(states[i], values[i])
                opt.step()

    best, best_cpu = float("inf"), float("inf")
    with flush_denormals() if not plain else contextlib.nullcontext():
        run(30)
        for _ in range(3):
            start, start_cpu = time.perf_counter(), time.thread_time()
            run(n_updates)
            best = min(best, (time.perf_counter() - start) / n_updates)
            best_cpu = min(best_cpu, (time.thread_time() - start_cpu) / n_updates)
    return best, best_cpu


class _Timed:
    """Wraps a callable, accumulating its wall time."""

    def __init__(self, fn):
        self.fn, self.seconds = fn, 0.0

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start


def bench_collection(policy: str, n_episodes: int, epsilon: float = 0.1) -> dict:
    from socialzoo.envs import SocialNavCore
    from socialzoo.rl.episodes import episode_seed, run_episode

    cfg = train_env(POLICIES[policy])
    torch.manual_seed(0)
    net = build_network({"kind": policy, "dims": {}})
    core = SocialNavCore(cfg, batch_size=1)
    predictor = HumanPredictor(cfg, "model")
    planner = LookaheadPlanner(net, cfg)
    actor = LookaheadActor(planner, predictor, core=core)
    run_episode(core, actor, 0, episode_seed(0, "train", 0), epsilon, exploration_rng(0, 0))
    step = core.step = _Timed(core.step)
    predict = predictor.from_core = _Timed(predictor.from_core)
    evaluate = planner.evaluate = _Timed(planner.evaluate)
    steps = 0
    start = time.perf_counter()
    for k in range(1, n_episodes + 1):
        steps += run_episode(core, actor, k, episode_seed(0, "train", k), epsilon,
                             exploration_rng(0, k)).steps
    total = time.perf_counter() - start
    simulation = step.seconds + predict.seconds
    return {"seconds_per_episode": total / n_episodes, "steps_per_episode": steps / n_episodes,
            "ms_per_step": 1e3 * total / steps, "simulation_s": simulation,
            "action_selection_s": evaluate.seconds,
            "other_s": total - simulation - evaluate.seconds, "total_s": total}


def bench_actor_critic(policy: str, demos, n_batches: int) -> dict:
    """The actor-critic learner (``lstm_rl``): imitation batches, then ``n_batches`` PPO
    iterations of 16 episodes (collection and update timed apart), extrapolated to the
    reference budget (3,000 IL episodes, 50 IL epochs, 10,000 RL episodes)."""
    from socialzoo.rl.actor_critic import ActorCriticLearner, imitation_data

    cfg = train_env(ACTOR_CRITIC[policy])
    torch.manual_seed(0)
    learner = ActorCriticLearner(build_network({"kind": policy, "dims": {}}), cfg, seed=0)
    data = imitation_data(demos, cfg)
    start = time.perf_counter()
    learner.imitation(data, epochs=1)
    il_batch_s = (time.perf_counter() - start) / math.ceil(data.shape[0] / BATCH)
    transitions_per_episode = data.shape[0] / len(demos)
    learner.update(learner.collect(range(1000, 1002)))  # warm up
    collect_s = update_s = 0.0
    per_batch = learner.settings.episodes_per_batch
    for b in range(n_batches):
        start = time.perf_counter()
        rollout = learner.collect(range(b * per_batch, (b + 1) * per_batch))
        collect_s += time.perf_counter() - start
        start = time.perf_counter()
        learner.update(rollout)
        update_s += time.perf_counter() - start
    episodes = n_batches * per_batch
    il_transitions = min(CAPACITY, IL_EPISODES * transitions_per_episode)  # as the trainer
    il_s = (IL_EPOCHS * il_transitions / BATCH) * il_batch_s
    rl_s = RL_EPISODES * (collect_s + update_s) / episodes
    return {"n_humans": ACTOR_CRITIC[policy], "episodes_per_batch": per_batch,
            "collect_s_per_episode": collect_s / episodes,
            "update_s_per_episode": update_s / episodes,
            "il_ms_per_batch": 1e3 * il_batch_s,
            "extrapolated_full_run_min": {"il_epochs": il_s / 60, "rl": rl_s / 60}}


def bench_slice(policy: str, n_episodes: int) -> float:
    """Measured wall seconds per RL episode of a real Trainer run (process collector)."""
    from socialzoo.rl.trainer import ILSettings, RLSettings, Trainer, TrainSettings

    settings = TrainSettings(policy=policy, env=train_env(POLICIES[policy]),
                             il=ILSettings(episodes=32, epochs=1),
                             train=RLSettings(episodes=n_episodes, val_episodes=0,
                                              checkpoint_interval=10 ** 9),
                             final_eval_episodes=0)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(settings, tmp, progress=False, tensorboard=False)
        trainer.run()
        t = trainer.timings
        return (t["rl_wait"] + t["rl_update"] + t["rl_other"]) / n_episodes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--updates", type=int, default=300, help="timed batches per repeat")
    parser.add_argument("--episodes", type=int, default=6, help="timed collection episodes")
    parser.add_argument("--slice", type=int, default=0, help="also run N real RL episodes")
    parser.add_argument("--policies", nargs="+", default=[*POLICIES, *ACTOR_CRITIC])
    parser.add_argument("--ppo-batches", type=int, default=2,
                        help="timed PPO iterations (16 episodes each) of lstm_rl")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results/train_speed.json"))
    args = parser.parse_args()
    from socialzoo.sim import set_sim_threads

    set_sim_threads(1)  # as the learner and the collector run (see Trainer.run)
    torch.set_num_threads(1)
    steal = StealMeter()
    results, actor_critic = {}, {}
    for policy in args.policies:
        if policy in ACTOR_CRITIC:
            cfg = train_env(ACTOR_CRITIC[policy])
            run_demonstrations(cfg, [1000], seed=0, slots=1)
            start = time.perf_counter()
            demos = run_demonstrations(cfg, list(range(64)), seed=0, slots=32)
            demo_s = (time.perf_counter() - start) / len(demos)
            row = bench_actor_critic(policy, demos, args.ppo_batches)
            row["demo_episodes_per_s"] = 1.0 / demo_s
            row["extrapolated_full_run_min"]["il_collect"] = IL_EPISODES * demo_s / 2 / 60
            actor_critic[policy] = row
            continue
        cfg = train_env(POLICIES[policy])
        run_demonstrations(cfg, [1000], seed=0, slots=1)  # compile / warm up
        start = time.perf_counter()
        demos = run_demonstrations(cfg, list(range(64)), seed=0, slots=32)
        demo_s = (time.perf_counter() - start) / len(demos)
        rates = gemm_rates()  # beside the batches: the load changes during the run
        gemm = max(rates.values())
        update_s, update_cpu_s = bench_updates(policy, demos, args.updates)
        autograd_s, _ = bench_updates(policy, demos, args.updates, mode="autograd")
        plain_s, _ = bench_updates(policy, demos, args.updates, mode="plain")
        bf16_s = (bench_updates(policy, demos, args.updates, mode="bfloat16")[0]
                  if native_bfloat16(torch.device("cpu")) else None)
        flops, floor_s = batch_flops(policy, demos)
        coll = bench_collection(policy, args.episodes)
        rl_update_ep = BATCHES * update_s
        il = IL_EPISODES * demo_s / 2 + IL_EPOCHS * (CAPACITY / BATCH) * update_s
        overlapped = il + RL_EPISODES * max(rl_update_ep, coll["seconds_per_episode"])
        inline = il + RL_EPISODES * (rl_update_ep + coll["seconds_per_episode"])
        busy = rl_update_ep + coll["seconds_per_episode"]
        row = {
            "n_humans": POLICIES[policy], "ms_per_update": 1e3 * update_s,
            "cpu_ms_per_update": 1e3 * update_cpu_s,
            "ms_per_update_autograd": 1e3 * autograd_s,
            "ms_per_update_plain_pytorch": 1e3 * plain_s,
            "ms_per_update_bfloat16": 1e3 * bf16_s if bf16_s else None,
            "gemm_gflops": gemm, "gemm_gflops_by_library": rates,
            "batch_mflop": flops / 1e6,
            "batch_gflops": flops / update_s / 1e9,
            "batch_gemm_fraction": flops / update_s / 1e9 / gemm,
            "floor_ms_per_update": 1e3 * floor_s,
            "floor_gemm_fraction": flops / floor_s / 1e9 / gemm,
            "floor_fraction": floor_s / update_s,
            "updates_per_s": 1.0 / update_s,
            "collect_episodes_per_s": 1.0 / coll["seconds_per_episode"],
            "collect": coll, "demo_episodes_per_s": 1.0 / demo_s,
            "share": {"simulation": coll["simulation_s"] / coll["total_s"]
                      * coll["seconds_per_episode"] / busy,
                      "action_selection": coll["action_selection_s"] / coll["total_s"]
                      * coll["seconds_per_episode"] / busy,
                      "updates": rl_update_ep / busy},
            "extrapolated_full_run_min": {"process_lag1": overlapped / 60,
                                          "inline": inline / 60,
                                          "floor_updates_only": (RL_EPISODES * BATCHES
                                                                 * update_s) / 60,
                                          "floor_updates_only_cpu": (RL_EPISODES * BATCHES
                                                                     * update_cpu_s) / 60},
        }
        if args.slice:
            per_episode = bench_slice(policy, args.slice)
            row["slice"] = {"episodes": args.slice, "wall_s_per_episode": per_episode,
                            "extrapolated_rl_min": RL_EPISODES * per_episode / 60}
        results[policy] = row
    header = (f"{'policy':13s} {'ms/update':>9s} {'cpu ms':>6s} {'autogr':>6s} {'plain':>6s} "
              f"{'GEMM':>5s} {'GF/s':>5s} {'ratio':>5s} {'floor':>5s} {'upd/s':>7s} "
              f"{'coll ep/s':>9s} "
              f"{'ms/step':>8s} {'sim':>5s} {'select':>6s} {'update':>6s} "
              f"{'full run min (overlap / inline)':>32s}")
    print(header)
    for policy, r in results.items():
        s, f = r["share"], r["extrapolated_full_run_min"]
        print(f"{policy:13s} {r['ms_per_update']:9.2f} {r['cpu_ms_per_update']:6.2f} "
              f"{r['ms_per_update_autograd']:6.2f} {r['ms_per_update_plain_pytorch']:6.2f} "
              f"{r['gemm_gflops']:5.1f} {r['batch_gflops']:5.1f} "
              f"{r['batch_gemm_fraction']:5.2f} {r['floor_ms_per_update']:5.2f} "
              f"{r['updates_per_s']:7.0f} "
              f"{r['collect_episodes_per_s']:9.2f} {r['collect']['ms_per_step']:8.2f} "
              f"{s['simulation']:5.0%} {s['action_selection']:6.0%} {s['updates']:6.0%} "
              f"{f['process_lag1']:15.1f} / {f['inline']:.1f}")
        if "slice" in r:
            print(f"{'':7s} measured slice: {r['slice']['wall_s_per_episode']:.3f} s/episode "
                  f"-> RL part {r['slice']['extrapolated_rl_min']:.1f} min")
    for policy, r in actor_critic.items():
        f = r["extrapolated_full_run_min"]
        print(f"{policy:7s} actor-critic: collect {r['collect_s_per_episode']:.3f} s/ep, PPO "
              f"update {r['update_s_per_episode']:.3f} s/ep, IL {r['il_ms_per_batch']:.2f} "
              f"ms/batch -> full run {sum(f.values()):.1f} min (IL collect "
              f"{f['il_collect']:.1f} + IL epochs {f['il_epochs']:.1f} + RL {f['rl']:.1f})")
    results.update(actor_critic)
    payload = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "torch": torch.__version__, "torch_threads": 1,
                           "load_average": os.getloadavg(),
                           "cpu_steal_fraction": steal.fraction()},
               "settings": {"scenario": "hs", "human_model": "hsfm", "human_dt": 0.0125,
                            "batch": BATCH, "batches_per_episode": BATCHES,
                            "rl_episodes": RL_EPISODES, "il_episodes": IL_EPISODES,
                            "il_epochs": IL_EPOCHS, "capacity": CAPACITY},
               "results": results}
    atomic_write_text(args.out, json.dumps(payload, indent=2))
    stolen = payload["machine"]["cpu_steal_fraction"]
    if stolen is not None:
        print(f"CPU time stolen by the hypervisor during the benchmark: {stolen:.0%}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
