"""The training-free robot policies (BP, SSP) and the shared policy interface."""

from __future__ import annotations

import numpy as np
import pytest

import socialzoo
from socialzoo.policies import POLICIES, make_policy


def observation(robot_xy=(0.0, -7.0), goal=(0.0, 7.0), humans=()):
    robot = np.array([*robot_xy, 0.0, 0.0, *goal, 0.3, 1.0, np.pi / 2], np.float32)
    rows = [[x, y, 0.0, 0.0, 0.3, 0.0, 0.0] for x, y in humans]
    return {"robot": robot, "humans": np.array(rows, np.float32).reshape(-1, 7)}


def test_registry_lists_baselines_and_rejects_unknown_names_and_options():
    assert {"bp", "ssp"} <= set(POLICIES)
    with pytest.raises(ValueError, match="unknown robot policy 'dwa'"):
        make_policy("dwa")
    with pytest.raises(ValueError, match="needs no checkpoint"):
        make_policy("bp", checkpoint="model.pt")
    with pytest.raises(ValueError, match="safety_distance"):
        make_policy("ssp", safety_distance=-1.0)


def test_bp_heads_straight_to_the_goal_at_v_max():
    action = make_policy("bp").act(observation(robot_xy=(1.0, 1.0), goal=(4.0, 5.0)))
    np.testing.assert_allclose(action, [0.6, 0.8], rtol=1e-6)
    humans_in_the_way = observation(humans=[(0.0, -6.0)])
    np.testing.assert_allclose(make_policy("bp").act(humans_in_the_way), [0.0, 1.0], atol=1e-7)


@pytest.mark.slow
def test_bp_episode_is_a_straight_line():
    env = socialzoo.parallel_env(n_humans=0)
    policy = make_policy("bp")
    obs, _ = env.reset(seed=3)
    policy.reset(env.config)
    while env.agents:
        obs, _, _, _, infos = env.step({"robot": policy.act(obs["robot"])})
    record = env.episode_record
    assert infos["robot"]["outcome"] == "success"
    np.testing.assert_allclose(record.robot_position[:, 0], 0.0, atol=1e-9)
    assert infos["robot"]["socialzoo"]["path_length"] == pytest.approx(14.0 - 0.25, abs=1e-9)


def test_ssp_stops_next_to_a_human_and_goes_otherwise():
    ssp = make_policy("ssp")
    # surface distance 0.45 - 0.6 < 0.2 -> stop
    np.testing.assert_array_equal(ssp.act(observation(humans=[(0.45, -7.0)])), [0.0, 0.0])
    # surface distance 0.9 - 0.6 = 0.3 > 0.2 -> BP
    np.testing.assert_allclose(ssp.act(observation(humans=[(0.9, -7.0)])), [0.0, 1.0], atol=1e-7)
    np.testing.assert_allclose(ssp.act(observation()), [0.0, 1.0], atol=1e-7)


def test_policies_refuse_envs_they_cannot_drive():
    env = socialzoo.parallel_env(n_humans=1, action_type="discrete")
    with pytest.raises(ValueError, match="action_type"):
        make_policy("bp").reset(env.config)
    env = socialzoo.parallel_env(n_humans=1, robot_kinematics="unicycle")
    with pytest.raises(ValueError, match="holonomic"):
        make_policy("ssp").reset(env.config)


@pytest.mark.slow
def test_orca_robot_sidesteps_a_head_on_human():
    env = socialzoo.parallel_env(n_humans=1)
    orca = make_policy("orca")
    orca.reset(env.config)
    obs = observation(robot_xy=(0.0, -7.0), goal=(0.0, 7.0), humans=[(0.0, -5.5)])
    obs["humans"][0, 3] = -1.0  # walking straight at the robot
    action = orca.act(obs)
    assert np.linalg.norm(action) <= 1.0 + 1e-9
    assert abs(action[0]) > 0.05  # leaves the collision course sideways
    free = orca.act(observation(robot_xy=(0.0, -7.0), goal=(0.0, 7.0)))
    np.testing.assert_allclose(free, [0.0, 1.0], atol=1e-9)  # alone: BP


def test_orca_robot_completes_episodes_without_collisions():
    env = socialzoo.parallel_env(n_humans=5, human_model="sfm")
    orca = make_policy("orca")
    outcomes = []
    for seed in (1000, 1001, 1002):
        obs, _ = env.reset(seed=seed)
        orca.reset(env.config)
        while env.agents:
            obs, _, _, _, infos = env.step({"robot": orca.act(obs["robot"])})
        outcomes.append(infos["robot"]["outcome"])
    assert "collision" not in outcomes


@pytest.mark.parametrize("name", ["bp", "ssp", "orca"])
def test_policies_take_the_flat_observation_or_its_structured_view(name):
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=4)
    obs, _ = env.reset(seed=11)
    for _ in range(8):  # into the crowd, so SSP and ORCA react to the humans
        obs, *_ = env.step({"robot": make_policy("bp").act(obs["robot"])})
    policy = make_policy(name)
    policy.reset(env.config)
    flat = obs["robot"]
    structured = socialzoo.envs.split_robot_observation(flat)
    np.testing.assert_array_equal(policy.act(flat), policy.act(structured))
    with pytest.raises(ValueError, match="9 \\+ 7k entries, got 12"):
        policy.act(np.zeros(12, np.float32))
