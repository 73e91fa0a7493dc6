"""RLlib on the environment: ``ParallelPettingZooEnv`` with two policies, one for the
robot and one shared by the humans (PPO, RLlib's new API stack).

RLlib is heavy and pins its own Gymnasium, so it is not part of socialzoo's extras or CI;
install it beside socialzoo in its own environment (checked by hand with ray 2.60.0):

    pip install "ray[rllib]==2.60.0"
    python examples/rllib_parallel_pettingzoo.py --iterations 50
    python examples/rllib_parallel_pettingzoo.py --iterations 1   # a minute: the check

The robot and the humans have different spaces ([9 + 7N] vs [16 + 7(N-1)] observations,
velocity vs intent actions): RLlib's multi-agent policies keep them apart, which a single
shared policy (the SuperSuit recipe) cannot.
"""

from __future__ import annotations

import argparse

from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

import socialzoo

ENV_OPTIONS = {"scenario": "cc", "human_model": "hsfm", "n_humans": 3,
               "observation_frame": "goal", "progress_reward": 1.0, "max_cycles": 100}


def policy_of(agent_id: str, *args, **kwargs) -> str:
    """The robot has its own policy; every human shares "human"."""
    return "robot" if agent_id == "robot" else "human"


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description="RLlib PPO on socialzoo's ParallelEnv")
    parser.add_argument("--iterations", type=int, default=50)
    args = parser.parse_args(argv)
    register_env("socialzoo", lambda config: ParallelPettingZooEnv(
        socialzoo.parallel_env(**config)))
    config = (PPOConfig()
              .environment("socialzoo", env_config=ENV_OPTIONS)
              .multi_agent(policies={"robot", "human"}, policy_mapping_fn=policy_of)
              .env_runners(num_env_runners=0)
              .training(train_batch_size_per_learner=400, minibatch_size=100,
                        num_epochs=2))
    algo = config.build_algo()
    result: dict = {}
    for i in range(args.iterations):
        result = algo.train()
        returns = result["env_runners"].get("agent_episode_returns_mean", {})
        print(f"iteration {i}: mean return per agent {returns}")
    algo.stop()
    return result


if __name__ == "__main__":
    main()
