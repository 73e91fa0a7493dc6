"""A learned crowd through the common recipe: SuperSuit + Stable-Baselines3, humans only.

In the humans-only env (``robot=False``) every agent is a human with the same observation
and action spaces, so SuperSuit turns the N humans into N slots of one SB3 vector env and
PPO trains ONE policy shared by all of them (parameter sharing). That policy then drives
the humans of a robot env: pass its actions for the humans in ``step`` (a human's
observation has the same layout with a robot: the robot's 6 features are then filled in).

Heterogeneous set-ups (the robot and the humans learning together, or humans with
different spaces) do not fit this recipe: SuperSuit's vector env needs every agent to
share spaces and policy. Use a multi-agent library there: torchrl's ``PettingZooWrapper``
groups (``examples/torchrl_mappo.py``), RLlib's multi-agent policies
(``examples/rllib_parallel_pettingzoo.py``) or BenchMARL (``examples/benchmarl_task.py``).

    pip install -e '.[sb3]'
    python examples/supersuit_sb3_learned_crowd.py --timesteps 200000
    python examples/supersuit_sb3_learned_crowd.py --timesteps 240 --episodes 1   # CI
"""

from __future__ import annotations

import argparse

import numpy as np
import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecMonitor

import socialzoo
from socialzoo.metrics.crowd import crowd_metrics

CROWD = {"scenario": "cc", "human_model": "hsfm", "n_humans": 5}


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description="a shared human policy with SuperSuit + SB3")
    parser.add_argument("--timesteps", type=int, default=200_000)
    parser.add_argument("--episodes", type=int, default=5, help="test episodes with a robot")
    args = parser.parse_args(argv)

    humans_only = socialzoo.parallel_env(robot=False, **CROWD)
    vec = ss.pettingzoo_env_to_vec_env_v1(humans_only)  # one slot per human
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="stable_baselines3")
    model = PPO("MlpPolicy", VecMonitor(vec), n_steps=24, batch_size=60)
    model.learn(args.timesteps)

    # the learned crowd around a robot that walks straight to its goal
    env = socialzoo.parallel_env(**CROWD)
    success = []
    for k in range(args.episodes):
        obs, _ = env.reset(seed=1000 + k)
        while env.agents:
            robot = obs["robot"]
            to_goal = robot[4:6] - robot[0:2]
            actions = {"robot": to_goal / max(np.linalg.norm(to_goal), 1e-9)}
            for h in env.config.human_names:
                actions[h] = model.predict(obs[h], deterministic=True)[0]
            obs, _, _, _, infos = env.step(actions)
        success.append(crowd_metrics(env.episode_record, robot=True)["human_success"])
    result = {"human_success": float(np.mean(success)),
              "robot_success": float(infos["robot"]["socialzoo"]["success"])}
    print(result)
    return result


if __name__ == "__main__":
    main()
