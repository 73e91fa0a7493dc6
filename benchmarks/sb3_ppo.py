"""Off-the-shelf RL on the Gymnasium view: Stable-Baselines3 PPO with the documented recipe
in CC among 5 HSFM humans, trained until it succeeds in >= 90 % of the test episodes.

The recipe (``docs/tutorials/off_the_shelf_rl.md``): the robot's observation in its goal
frame (``observation_frame="goal"``), the shaped reward (``progress_reward=1``: +1 per m
of progress toward the goal on top of the study's +1 / -0.25 / discomfort terms),
observations normalised by SB3's ``VecNormalize`` (rewards left as they are), 8 envs,
PPO's defaults otherwise (``n_steps`` 256 per env, batch 256, 10 epochs, gamma 0.99,
lr 3e-4, MLP 64-64). The study's reward stays the env's default; only training sees the
shaped one, and success is the study's (``info["socialzoo"]["success"]``).

Every ``--eval-every`` steps the deterministic policy is tested on ``--eval-episodes``
episodes with seeds 1000 + k (the study's test seeds, the same episodes every time);
training stops once the success rate reaches ``--target`` or at ``--max-steps``. Writes
``benchmarks/results/sb3_ppo.json`` after every evaluation (steps, wall time, success,
collision and timeout rates), so an interrupted run keeps its curve; ``--out`` also saves
the model.

    python benchmarks/sb3_ppo.py [--max-steps 2000000] [--eval-every 50000]
        [--eval-episodes 100] [--target 0.9] [--seed 0] [--out runs/sb3_ppo]

Needs ``pip install -e '.[sb3]'``. CPU-heavy: about 1.5k env steps/s on one idle core.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import gymnasium
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import socialzoo
from socialzoo.utils.io import atomic_write_text

#: The env of the benchmark: the study's CC setting with the learner-facing options.
ENV_OPTIONS = {"scenario": "cc", "human_model": "hsfm", "n_humans": 5,
               "observation_frame": "goal", "progress_reward": 1.0}
#: PPO's settings (SB3's defaults, written out).
PPO_OPTIONS = {"n_steps": 256, "batch_size": 256, "n_epochs": 10, "gamma": 0.99,
               "learning_rate": 3e-4, "gae_lambda": 0.95, "clip_range": 0.2,
               "ent_coef": 0.0}
N_ENVS = 8
RESULT = Path(__file__).resolve().parent / "results" / "sb3_ppo.json"


def make_vec_env(seed: int) -> VecNormalize:
    """The 8 training envs, observations normalised (running mean and std)."""
    envs = DummyVecEnv([lambda: gymnasium.make("socialzoo/SocialNav-v0", **ENV_OPTIONS)
                        for _ in range(N_ENVS)])
    envs.seed(seed)
    return VecNormalize(envs, norm_obs=True, norm_reward=False, gamma=PPO_OPTIONS["gamma"])


def evaluate(model: PPO, normalizer: VecNormalize, episodes: int) -> dict[str, float]:
    """The deterministic policy on ``episodes`` test episodes (seeds 1000 + k): outcome
    rates and the mean time to goal (s) of the successful ones (the study's metrics)."""
    env = gymnasium.make("socialzoo/SocialNav-v0", **ENV_OPTIONS)
    outcomes, times = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=1000 + k)
        done = False
        while not done:
            action, _ = model.predict(normalizer.normalize_obs(obs), deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        outcomes.append(info["outcome"])
        if info["outcome"] == "success":
            times.append(info["socialzoo"]["time_to_goal"])
    rate = {o: outcomes.count(o) / episodes for o in ("success", "collision", "timeout")}
    return {**rate, "time_to_goal": float(np.mean(times)) if times else None}


class Progress(BaseCallback):
    """Evaluates every ``every`` steps, records the curve, stops at the target."""

    def __init__(self, args: argparse.Namespace, start: float) -> None:
        super().__init__()
        self.args, self.start, self.next_eval = args, start, args.eval_every
        self.curve: list[dict] = []
        self.reached: dict | None = None

    def _on_step(self) -> bool:
        if self.num_timesteps < self.next_eval:
            return True
        self.next_eval += self.args.eval_every
        train_wall = time.perf_counter() - self.start
        eval_start = time.perf_counter()
        result = evaluate(self.model, self.model.get_env(), self.args.eval_episodes)
        point = {"steps": self.num_timesteps, "wall_s": round(train_wall, 1),
                 "eval_wall_s": round(time.perf_counter() - eval_start, 1), **result}
        self.curve.append(point)
        print(json.dumps(point), flush=True)
        if result["success"] >= self.args.target and self.reached is None:
            self.reached = point
        write_result(self.args, self.curve, self.reached)
        return self.reached is None


def write_result(args: argparse.Namespace, curve: list[dict], reached: dict | None) -> None:
    RESULT.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "env": ENV_OPTIONS, "ppo": PPO_OPTIONS, "n_envs": N_ENVS, "normalize_obs": True,
        "seed": args.seed, "target": args.target, "eval_episodes": args.eval_episodes,
        "eval_seeds": f"1000..{1000 + args.eval_episodes - 1}",
        "reached": reached, "curve": curve,
        "machine": {"cpu_count": os.cpu_count(), "torch_threads": torch.get_num_threads(),
                    "python": platform.python_version(), "socialzoo": socialzoo.__version__},
        "note": "wall_s: training wall time (s) until that evaluation, evaluations excluded",
    }
    atomic_write_text(RESULT, json.dumps(payload, indent=2) + "\n")


def main(argv: list[str] | None = None) -> dict | None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max-steps", type=int, default=2_000_000)
    parser.add_argument("--eval-every", type=int, default=50_000)
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--target", type=float, default=0.9)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    envs = make_vec_env(args.seed)
    model = PPO("MlpPolicy", envs, seed=args.seed, verbose=0, **PPO_OPTIONS)
    callback = Progress(args, time.perf_counter())
    model.learn(args.max_steps, callback=callback)
    write_result(args, callback.curve, callback.reached)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        model.save(args.out / "model.zip")
        envs.save(str(args.out / "vecnormalize.pkl"))
    print("reached" if callback.reached else "not reached", json.dumps(callback.reached))
    return callback.reached


if __name__ == "__main__":
    main()
