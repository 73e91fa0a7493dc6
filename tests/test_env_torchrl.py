"""The environment under torchrl's PettingZooWrapper: groups "robot" and "human", a random
rollout, and the scripted-human module reproducing the default crowd."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs import PettingZooWrapper

import socialzoo
from socialzoo.envs import split_human_observation, split_robot_observation
from socialzoo.policies import ScriptedHumanModule
from socialzoo.sim import MODELS

SEED = 1000

pytestmark = pytest.mark.filterwarnings("ignore:PettingZoo in TorchRL is tested:UserWarning")


class ConstantAction(nn.Module):
    """A fixed policy: the same action for every agent of its group."""

    def __init__(self, action) -> None:
        super().__init__()
        self.register_buffer("action", torch.as_tensor(action, dtype=torch.float32))

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self.action.expand(*observation.shape[:-1], 2).clone()


def robot_module(action=(0.0, 0.9)) -> TensorDictModule:
    return TensorDictModule(ConstantAction(action), in_keys=[("robot", "observation")],
                            out_keys=[("robot", "action")])


def human_module(model: str) -> TensorDictModule:
    return TensorDictModule(ScriptedHumanModule(model), in_keys=[("human", "observation")],
                            out_keys=[("human", "action")])


def _self(observation: torch.Tensor) -> torch.Tensor:
    """The humans' own features [..., 10] of their flat observations [..., L]."""
    return split_human_observation(observation)["self"]


def wrap(**options) -> PettingZooWrapper:
    return PettingZooWrapper(env=socialzoo.parallel_env(**options))


def test_wrapper_groups_and_specs():
    env = wrap(n_humans=3)
    assert env.group_map == {"robot": ["robot"], "human": ["human_0", "human_1", "human_2"]}
    obs = env.observation_spec
    assert obs["robot", "observation"].shape == (1, 9 + 7 * 3)
    assert obs["human", "observation"].shape == (3, 16 + 7 * 2)
    robot = split_robot_observation(obs["robot", "observation"].zero())
    assert robot["robot"].shape == (1, 9)
    assert robot["humans"].shape == (1, 3, 7)
    human = split_human_observation(obs["human", "observation"].zero())
    assert human["self"].shape == (3, 10)
    assert human["robot"].shape == (3, 6)
    assert human["others"].shape == (3, 2, 7)
    assert env.full_action_spec["robot", "action"].shape == (1, 2)
    assert env.full_action_spec["human", "action"].shape == (3, 2)


def test_random_rollout_runs():
    env = wrap(n_humans=3, time_limit=3.0)
    td = env.rollout(40)
    steps = td.batch_size[0]
    assert 1 <= steps <= 12  # the episode lasts at most 3 s = 12 robot steps
    assert bool(td["next", "done"][-1])
    assert not td["next", "done"][:-1].any()
    assert td["next", "robot", "reward"].shape == (steps, 1, 1)
    assert td["next", "human", "reward"].shape == (steps, 3, 1)
    # the random human actions were applied: humans were handed to the "policy"
    assert td["next", "human", "reward"].abs().sum() > 0
    env.check_env_specs()


@pytest.mark.parametrize("model", ["sfm", "hsfm", "orca"])
def test_scripted_human_module_reproduces_the_default_crowd(model):
    """torchrl always passes every agent's action: with the scripted-human module the
    crowd is the one a plain ParallelEnv scripts by itself (float32 observations)."""
    if model not in MODELS:
        pytest.skip(f"motion model {model!r} is not registered")
    options = {"scenario": "cc", "human_model": model, "n_humans": 5}
    plain = socialzoo.parallel_env(**options)
    plain.reset(seed=SEED)
    action = np.array([0.0, 0.9], np.float32)
    crowd, robot_rewards = [], []
    while plain.agents:
        _, rewards, *_ = plain.step({"robot": action})
        crowd.append(plain.core.state.position[0].copy())
        robot_rewards.append(rewards["robot"])
    crowd = np.array(crowd)
    assert len(crowd) > 40  # a whole episode (the robot crosses the circle)

    env = wrap(**options)
    policy = TensorDictSequential(robot_module(action), human_module(model))
    td = env.rollout(400, policy, auto_reset=False, tensordict=env.reset(seed=SEED))
    seen = _self(td["next", "human", "observation"])[..., :2].numpy().astype(np.float64)
    assert seen.shape == crowd.shape
    assert np.abs(seen - crowd).max() <= 1e-6
    np.testing.assert_allclose(td["next", "robot", "reward"][:, 0, 0].numpy(), robot_rewards,
                               atol=1e-7)
    final = env._env.core.state.position[0]
    assert np.abs(final - crowd[-1]).max() <= 1e-6


def test_swapping_the_human_module_hands_the_crowd_over():
    """Replacing the scripted module by another policy (here: walk +x at 0.5 m/s) is all
    it takes to drive the humans from outside."""
    options = {"scenario": "cc", "human_model": "sfm", "robot_visible": False,
               "time_limit": 4.0}
    walkers = TensorDictModule(ConstantAction((0.5, 0.0)),
                               in_keys=[("human", "observation")],
                               out_keys=[("human", "action")])
    env = wrap(n_humans=1, **options)
    td = env.rollout(100, TensorDictSequential(robot_module((0.0, 0.0)), walkers),
                     auto_reset=False, tensordict=env.reset(seed=SEED))
    assert td.batch_size[0] == 16
    # a lone SFM human relaxes to the commanded velocity (tau = 0.5 s; 4 s is 8 tau)
    velocity = _self(td["next", "human", "observation"])[-1, 0, 2:4].numpy()
    np.testing.assert_allclose(velocity, [0.5, 0.0], atol=1e-3)
    crowd = wrap(n_humans=4, **options)
    moved = crowd.rollout(100, TensorDictSequential(robot_module((0.0, 0.0)), walkers),
                          auto_reset=False, tensordict=crowd.reset(seed=SEED))
    ref = crowd.rollout(100, TensorDictSequential(robot_module((0.0, 0.0)),
                                                  human_module("sfm")),
                        auto_reset=False, tensordict=crowd.reset(seed=SEED))
    start = _self(ref["human", "observation"])[0, :, :2].numpy()
    np.testing.assert_array_equal(_self(moved["human", "observation"])[0, :, :2].numpy(), start)
    ends = [_self(r["next", "human", "observation"])[-1, :, :2].numpy() for r in (moved, ref)]
    assert np.linalg.norm(ends[0] - ends[1], axis=1).min() > 1.0
    # the pair forces cancel in the sum, so the walkers' centre went as commanded:
    # about 0.5 m/s * (4 s - tau) along +x
    np.testing.assert_allclose((ends[0] - start).mean(axis=0), [1.75, 0.0], atol=0.01)
