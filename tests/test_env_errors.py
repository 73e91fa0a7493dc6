"""Bad actions and bad options give clear errors that name the offending value."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import socialzoo

GO = np.array([0.0, 1.0], np.float32)


@pytest.fixture
def env():
    e = socialzoo.parallel_env(n_humans=3)
    e.reset(seed=0)
    return e


# -- actions ----------------------------------------------------------------------------------


@pytest.mark.parametrize("agent, action, match", [
    ("robot", np.zeros(3), r"'robot' must have shape \(2,\), got shape \(3,\)"),
    ("robot", np.zeros((1, 2)), r"'robot' must have shape \(2,\), got shape \(1, 2\)"),
    ("robot", 0.5, r"'robot' must have shape \(2,\), got shape \(\)"),
    ("human_1", [1.0, 2.0, 3.0], r"'human_1' must have shape \(2,\)"),
    ("robot", "fast", "'robot' must be a numeric array"),
    ("robot", [np.nan, 0.0], "'robot' contains NaN or inf"),
    ("human_2", [0.0, np.inf], "'human_2' contains NaN or inf"),
])
def test_bad_action_values(env, agent, action, match):
    actions = {"robot": GO, agent: action}
    with pytest.raises(ValueError, match=match):
        env.step(actions)
    # nothing happened: the episode goes on from where it was
    assert env.core.time[0] == 0.0 and env.agents == env.possible_agents
    env.step({"robot": GO})


def test_unknown_agent(env):
    with pytest.raises(ValueError, match="unknown agents \\['human_3'\\]"):
        env.step({"robot": GO, "human_3": GO})
    with pytest.raises(ValueError, match="unknown agents \\['pedestrian'\\]"):
        env.step({"robot": GO, "pedestrian": GO})
    with pytest.raises(ValueError, match="unknown agent 'human_7'"):
        env.observation_space("human_7")
    with pytest.raises(ValueError, match="unknown agent 'bob'"):
        env.action_space("bob")


def test_missing_robot_action(env):
    with pytest.raises(ValueError, match="robot's action is required"):
        env.step({"human_0": GO})
    with pytest.raises(ValueError, match="must be a dict"):
        env.step(GO)


def test_step_before_reset_and_after_the_end():
    env = socialzoo.parallel_env(n_humans=1, time_limit=0.5)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step({"robot": GO})
    env.reset(seed=0)
    env.step({"robot": GO})
    env.step({"robot": GO})
    assert env.agents == []
    with pytest.raises(RuntimeError, match="episode is over: call reset"):
        env.step({"robot": GO})
    env.reset(seed=0)
    env.step({"robot": GO})  # fine again


def test_gym_view_step_after_the_end():
    env = gymnasium.make("socialzoo/SocialNav-v0", n_humans=0, time_limit=0.25).unwrapped
    env.reset(seed=0)
    *_, truncated, _ = env.step(GO)
    assert truncated
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(GO)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([np.nan, 0.0]))


@pytest.mark.parametrize("action, match", [
    (81, "robot action 81 is out of range"),
    (-1, "robot action -1 is out of range"),
    (2.0, "must be an integer"),
    (np.array([1, 2]), "must be an integer"),
])
def test_bad_discrete_actions(action, match):
    env = socialzoo.parallel_env(n_humans=1, action_type="discrete")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step({"robot": action})
    env.step({"robot": np.array([80])})  # a one-element int array is accepted


# -- options ---------------------------------------------------------------------------------


@pytest.mark.parametrize("options, match", [
    ({"n_human": 5}, r"unknown env option\(s\) \['n_human'\]"),
    ({"scenario": "mall"}, "unknown scenario 'mall'"),
    ({"human_model": "boids"}, "unknown motion model 'boids'"),
    ({"human_model": "sfm", "human_model_params": {"tau2": 1.0}},
     "unknown parameter 'tau2' for model 'sfm'"),
    ({"scenario": "cc", "scenario_params": {"radius": 3.0}}, "unknown parameter.*radius"),
    ({"n_humans": -1}, "n_humans must be an integer >= 0, got -1"),
    ({"n_humans": 2.5}, "n_humans must be an integer >= 0, got 2.5"),
    ({"reward_mode": "dense"}, "reward_mode must be one of .* got 'dense'"),
    ({"robot_kinematics": "diff"}, "robot_kinematics must be one of .* got 'diff'"),
    ({"action_type": "multi"}, "action_type must be one of .* got 'multi'"),
    ({"obs_dtype": "float16"}, "obs_dtype must be one of .* got 'float16'"),
    ({"render_mode": "ascii"}, "render_mode must be one of .* got 'ascii'"),
    ({"noise": -0.1}, "noise must be a finite number >= 0, got -0.1"),
    ({"gamma": 1.5}, r"gamma must be in \(0, 1\], got 1.5"),
    ({"robot_step": 0.0}, "robot_step must be a finite number > 0, got 0.0"),
    ({"robot_v_max": float("nan")}, "robot_v_max must be a finite number > 0, got nan"),
    ({"human_dt": 0.03}, "robot_step=0.25 s must be a whole multiple of human_dt=0.03 s"),
    ({"action_type": "discrete", "robot_kinematics": "unicycle"}, "holonomic"),
    ({"n_humans": 3, "external_humans": ["human_3"]}, r"external_humans \['human_3'\]"),
])
def test_bad_options(options, match):
    with pytest.raises(ValueError, match=match):
        socialzoo.parallel_env(**options)


def test_bad_options_through_the_other_views():
    with pytest.raises(ValueError, match="unknown scenario 'mall'"):
        socialzoo.env(scenario="mall")
    with pytest.raises(ValueError, match=r"unknown env option\(s\) \['speed'\]"):
        gymnasium.make("socialzoo/SocialNav-v0", speed=2.0)
    from socialzoo.envs.gym import SocialNavGymEnv

    # (gymnasium.make itself turns "human" into rgb_array + its HumanRendering wrapper)
    with pytest.raises(ValueError, match="only render_mode='rgb_array'"):
        SocialNavGymEnv(render_mode="human")


@pytest.mark.parametrize("scenario, n, match", [
    ("pt", 100, "scenario 'pt': n_humans=100"),
    ("pet", 100, "scenario 'pet': n_humans=100"),
    ("rc", 200, "scenario 'rc': n_humans=200"),
    ("cc", 120, "scenario 'cc': cannot fit n_humans=120"),
])
def test_impossible_scenarios(scenario, n, match):
    with pytest.raises(ValueError, match=match):
        socialzoo.parallel_env(scenario=scenario, n_humans=n).reset(seed=0)
