"""The fused bookkeeping of the env's step equals the plain numpy definitions."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from socialzoo.envs import EnvConfig, SocialNavCore
from socialzoo.envs.kernels import near_goal_slots
from socialzoo.scenarios import make_scenario
from socialzoo.scenarios.base import advance_goal_lists


@pytest.mark.parametrize("noise", [0.0, 0.2])
def test_fused_observations_equal_the_robot_and_human_observations(noise):
    core = SocialNavCore(EnvConfig(n_humans=4, noise=noise), batch_size=3)
    for b in range(3):
        core.reset(b, seed=b)
    core.step(np.full((3, 2), 0.5))
    streams = copy.deepcopy(core.noise_rngs)
    fused = core.observations(np.float32)
    core.noise_rngs = streams
    plain = (*core.robot_observation(dtype=np.float32), *core.human_observation(np.float32))
    for a, b in zip(fused, plain, strict=True):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)


def test_near_goal_slots_is_the_numpy_trigger_test():
    rng = np.random.default_rng(0)
    position = rng.uniform(-1.0, 1.0, (64, 3, 2))
    goal = position + rng.uniform(-0.4, 0.4, (64, 3, 2))
    trigger = np.where(rng.random((64, 3)) < 0.2, -np.inf, 0.3)
    to_goal = goal - position
    expected = np.flatnonzero((np.hypot(to_goal[..., 0], to_goal[..., 1])
                               <= trigger + 1e-9).any(axis=1))
    out = np.empty(64, dtype=np.int64)
    count = near_goal_slots(position, goal, trigger, out)
    np.testing.assert_array_equal(out[:count], expected)


def test_goal_lists_rotate_as_np_roll():
    layout = make_scenario("cc").sample(6, np.random.default_rng(3))
    lists = layout.goals.copy()
    position = layout.position.copy()
    position[[1, 4]] = layout.goal[[1, 4]] + 0.05  # two humans arrive
    arrived = advance_goal_lists(layout, position)
    np.testing.assert_array_equal(np.flatnonzero(arrived), [1, 4])
    expected = lists.copy()
    expected[arrived] = np.roll(lists[arrived], -1, axis=1)
    np.testing.assert_array_equal(layout.goals, expected)
    np.testing.assert_array_equal(layout.goal, layout.goals[:, 0])
