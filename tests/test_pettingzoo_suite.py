"""PettingZoo's complete test suite on the environment: api_test, parallel_api_test,
seed_test, parallel_seed_test, state_test, max_cycles_test and render_test; each check
beside a case where it must fail."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
    state_test,
)
from pettingzoo.utils import conversions

import socialzoo
from socialzoo.envs import EnvConfig

SHORT = {"n_humans": 3, "time_limit": 5.0}  # 20 robot steps per episode
# the API checkers warn about unbounded Box spaces (positions in metres): expected here
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")

OPTIONS = [{}, {"robot": False}, {"action_type": "discrete"},
           {"observation_frame": "goal", "progress_reward": 1.0}]


@pytest.mark.parametrize("options", OPTIONS)
def test_api_and_parallel_api(options):
    api_test(socialzoo.env(**SHORT, **options), num_cycles=40)
    parallel_api_test(socialzoo.parallel_env(**SHORT, **options), num_cycles=40)


@pytest.mark.parametrize("options", OPTIONS)
def test_seed_and_parallel_seed(options):
    seed_test(functools.partial(socialzoo.env, **SHORT, **options), num_cycles=40)
    parallel_seed_test(functools.partial(socialzoo.parallel_env, **SHORT, **options),
                       num_cycles=40)


def test_episode_end_infos_compare_equal_across_seeded_reruns():
    """A failed episode: its success-only metrics are None (NaN would make equal reruns
    compare unequal, which is what parallel_seed_test caught)."""
    ends = []
    for _ in range(2):
        env = socialzoo.parallel_env(n_humans=0, time_limit=1.0)
        env.reset(seed=3)
        while env.agents:
            _, _, _, _, infos = env.step({"robot": np.zeros(2)})  # stands still: timeout
        ends.append(infos["robot"]["socialzoo"])
    assert ends[0]["timeout"] == 1.0 and ends[0]["time_to_goal"] is None
    assert ends[0] == ends[1]
    # the NaN the metrics use in tables would not compare equal (what the suite checks)
    assert not data_equivalence({"time_to_goal": float("nan")}, {"time_to_goal": float("nan")})
    assert data_equivalence(ends[0], ends[1])


@pytest.mark.parametrize("options", [{}, {"robot": False}, {"obs_dtype": "float64"},
                                     {"n_humans": 0}])
def test_state(options):
    config = {**SHORT, **options}
    state_test(socialzoo.env(**config), socialzoo.parallel_env(**config), num_cycles=25)
    env = socialzoo.parallel_env(**config)
    env.reset(seed=0)
    state = env.state()
    assert state.dtype == np.dtype(env.config.obs_dtype) == env.state_space.dtype
    n = env.config.n_humans
    assert state.shape == env.state_space.shape == ((9 if env.config.robot else 0) + 10 * n,)
    # the AEC view (parallel_to_aec) exposes the same space
    assert socialzoo.env(**config).state_space == env.state_space


def test_state_test_rejects_a_state_of_another_dtype(monkeypatch):
    env = socialzoo.parallel_env(**SHORT)
    original = type(env).state
    monkeypatch.setattr(type(env), "state", lambda self: original(self).astype(np.float64))
    with pytest.raises(AssertionError, match="state space"):
        state_test(socialzoo.env(**SHORT), socialzoo.parallel_env(**SHORT), num_cycles=5)


def test_max_cycles_alias_and_max_cycles_test():
    max_cycles_test(socialzoo)
    assert EnvConfig(max_cycles=4).time_limit == 1.0
    assert EnvConfig(max_cycles=4).max_steps == 4
    assert EnvConfig(max_cycles=8, robot_step=0.5).time_limit == 4.0
    assert EnvConfig(max_cycles=20, time_limit=5.0).max_steps == 20  # consistent: accepted
    with pytest.raises(ValueError, match="contradicts"):
        EnvConfig(max_cycles=4, time_limit=5.0)
    for bad in (0, -1, 2.5, True, "4"):
        with pytest.raises(ValueError, match="max_cycles"):
            EnvConfig(max_cycles=bad)


def test_max_cycles_test_fails_without_the_alias(monkeypatch):
    """A module whose env ignores max_cycles must fail PettingZoo's check."""

    class Ignoring:
        @staticmethod
        def parallel_env(max_cycles):
            return socialzoo.parallel_env(**SHORT)

        @staticmethod
        def env(max_cycles):
            return conversions.parallel_to_aec(socialzoo.parallel_env(**SHORT))

    with pytest.raises(AssertionError):
        max_cycles_test(Ignoring)


def test_render_test(monkeypatch):
    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    render_test(functools.partial(socialzoo.env, **SHORT))
