"""Stable-Baselines3 PPO on the robot's Gymnasium view, with the learner-facing options.

The observation in the robot's goal frame and the shaped reward (progress toward the goal
on top of the study's terms) are what an off-the-shelf learner needs; the study's reward
stays the env's default. ``benchmarks/sb3_ppo.py`` runs the same recipe to >= 90 %
success (its steps and wall time are in ``benchmarks/results/sb3_ppo.json``).

    pip install -e '.[sb3]'
    python examples/sb3_ppo_gym.py --timesteps 300000      # a policy that reaches its goal
    python examples/sb3_ppo_gym.py --timesteps 512 --episodes 2   # seconds: the CI check
"""

from __future__ import annotations

import argparse

import gymnasium
from stable_baselines3 import PPO
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import socialzoo  # noqa: F401  (registers socialzoo/SocialNav-v0)

OPTIONS = {"scenario": "cc", "human_model": "hsfm", "n_humans": 5,
           "observation_frame": "goal", "progress_reward": 1.0}


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description="SB3 PPO on socialzoo/SocialNav-v0")
    parser.add_argument("--timesteps", type=int, default=300_000)
    parser.add_argument("--episodes", type=int, default=20, help="test episodes")
    args = parser.parse_args(argv)

    # Monitor writes info["episode"] = {r, l, t}; the study's metrics are info["socialzoo"]
    envs = DummyVecEnv([lambda: Monitor(gymnasium.make("socialzoo/SocialNav-v0", **OPTIONS))
                        for _ in range(4)])
    envs = VecNormalize(envs, norm_obs=True, norm_reward=False)
    model = PPO("MlpPolicy", envs, n_steps=128, batch_size=128, seed=0)
    model.learn(args.timesteps)

    env = gymnasium.make("socialzoo/SocialNav-v0", **OPTIONS)
    successes = 0.0
    for k in range(args.episodes):
        obs, _ = env.reset(seed=1000 + k)  # the study's test seeds
        done = False
        while not done:
            action, _ = model.predict(envs.normalize_obs(obs), deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += info["socialzoo"]["success"]
    rate = successes / args.episodes
    print(f"success rate over {args.episodes} test episodes: {rate:.2f}")
    return rate


if __name__ == "__main__":
    main()
