"""The study's reward in both modes, built by hand: goal, collision, discomfort, timeout,
plus the reward helpers and the discounted return gamma^(dt v_max) per step."""

from __future__ import annotations

import math

import numpy as np
import pytest

import socialzoo
from socialzoo.envs.reward import (
    COLLISION,
    NONE,
    SUCCESS,
    TIMEOUT,
    closest_approach,
    lookahead_min_distance,
    step_reward,
)

MODES = ["substeps", "lookahead"]
DT = 0.25
GAMMA_BAR = 0.9 ** 0.25


def scene(mode: str, robot, human=(5.0, -5.0), human_velocity=(0.0, 0.0), **options):
    """A CC env with the robot and one SFM human placed by hand.

    The robot is invisible to the human (so the human is not pushed) and the human's goal
    makes it keep ``human_velocity``: its own position when it stands (the desired force
    is off within its radius of the goal), else far along its velocity (|v| = v0 = 1).
    """
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=1,
                                 robot_visible=False, obs_dtype="float64", reward_mode=mode,
                                 **options)
    env.reset(seed=0)
    core = env.core
    core.robot.position[0] = robot
    human = np.asarray(human, dtype=np.float64)
    velocity = np.asarray(human_velocity, dtype=np.float64)
    goal = human + 100.0 * velocity if velocity.any() else human
    core.state.position[0, 0] = human
    core.state.velocity[0, 0] = velocity
    core.state.goal[0, 0] = goal
    core.layouts[0].goal[0] = goal
    core.layouts[0].goals[0, :] = goal
    return env


def step(env, action):
    obs, rewards, terminations, truncations, infos = env.step(
        {"robot": np.asarray(action, dtype=np.float64)})
    return rewards["robot"], terminations["robot"], truncations["robot"], infos["robot"]


def discomfort(d_min: float) -> float:
    return (d_min - 0.2) * 0.5 * DT


# -- hand-built cases, both modes -----------------------------------------------------------


@pytest.mark.parametrize("mode", MODES)
def test_reaching_the_goal(mode):
    env = scene(mode, robot=(0.0, 6.5))  # goal (0, 7); one step at 1 m/s ends 0.25 m away
    reward, terminated, truncated, info = step(env, (0.0, 1.0))
    assert reward == 1.0 and terminated and not truncated
    assert info["outcome"] == "success"
    assert info["discounted_return"] == 1.0


@pytest.mark.parametrize("mode", MODES)
def test_stopping_short_of_the_goal(mode):
    env = scene(mode, robot=(0.0, 6.4))  # ends 0.35 m away: more than the robot radius
    reward, terminated, truncated, info = step(env, (0.0, 1.0))
    assert reward == 0.0 and not terminated and not truncated
    assert info["outcome"] == "running"


@pytest.mark.parametrize("mode", MODES)
def test_collision(mode):
    env = scene(mode, robot=(0.0, 0.0), human=(0.8, 0.0))  # the gap of 0.2 m closes mid-step
    reward, terminated, truncated, info = step(env, (1.0, 0.0))
    assert reward == -0.25 and terminated and not truncated
    assert info["outcome"] == "collision"
    assert env.agents == []


@pytest.mark.parametrize("mode", MODES)
def test_collision_outranks_the_goal(mode):
    env = scene(mode, robot=(0.0, 6.5), human=(0.0, 7.2))  # a human stands on the goal
    reward, terminated, _, info = step(env, (0.0, 1.0))
    assert reward == -0.25 and terminated and info["outcome"] == "collision"


@pytest.mark.parametrize("mode", MODES)
def test_discomfort_at_a_standing_human(mode):
    env = scene(mode, robot=(0.0, 0.0), human=(1.0, 0.0))  # the gap ends at 1 - 0.25 - 0.6
    reward, terminated, truncated, info = step(env, (1.0, 0.0))
    assert reward == pytest.approx(discomfort(0.15), abs=1e-12)
    assert reward == pytest.approx(-0.00625, abs=1e-12)
    assert not terminated and not truncated and info["outcome"] == "running"


@pytest.mark.parametrize("mode", MODES)
def test_discomfort_at_an_approaching_human(mode):
    """Robot still, the human walks at it at 1 m/s: closest at the end of the step."""
    env = scene(mode, robot=(0.0, 0.0), human=(1.0, 0.0), human_velocity=(-1.0, 0.0))
    reward, *_ = step(env, (0.0, 0.0))
    assert reward == pytest.approx(discomfort(0.15), abs=1e-9)


@pytest.mark.parametrize("mode", MODES)
def test_no_discomfort_beyond_0_2_m(mode):
    env = scene(mode, robot=(0.0, 0.0), human=(1.06, 0.0))  # closest gap 0.21 m
    reward, terminated, *_ = step(env, (1.0, 0.0))
    assert reward == 0.0 and not terminated


def test_the_modes_differ_in_where_d_min_is_taken():
    """Walking away from a human 0.1 m off: the look-ahead's closest approach includes
    the start of the step (0.1 m); the substeps see the gap after the first substep."""
    expected = {"lookahead": discomfort(0.1), "substeps": discomfort(0.11)}
    for mode, value in expected.items():
        env = scene(mode, robot=(0.0, 0.0), human=(0.7, 0.0))
        reward, *_ = step(env, (-1.0, 0.0))
        assert reward == pytest.approx(value, abs=1e-12), mode
    assert expected["lookahead"] == pytest.approx(-0.0125)
    assert expected["substeps"] == pytest.approx(-0.01125)


def test_lookahead_predicts_from_the_current_velocities():
    """A human crossing the robot's path at 1 m/s but told to stop: the look-ahead
    (constant velocities) predicts the collision, the simulated substeps avoid it."""
    outcomes = {}
    for mode in MODES:
        # constant velocity: it would end at (0.5, -0.305), 0.59 m from the robot's centre;
        # braking (tau = 0.5 s) it covers 0.198 m instead and stays 0.015 m clear
        env = scene(mode, robot=(0.0, 0.0), human=(0.5, -0.555), human_velocity=(0.0, 1.0))
        _, _, _, _, infos = env.step({"robot": np.zeros(2), "human_0": np.zeros(2)})
        outcomes[mode] = infos["robot"]["outcome"]
        if mode == "substeps":
            assert infos["robot"]["min_distance"] == pytest.approx(
                math.hypot(0.5, -0.555 + 0.5 * (1 - 0.98 ** 25)) - 0.6, abs=1e-9)
    assert outcomes == {"lookahead": "collision", "substeps": "running"}


def test_robot_human_overlap_counts_even_when_the_human_cannot_see_the_robot():
    env = scene("substeps", robot=(0.0, 0.0), human=(0.5, 0.0))
    reward, terminated, _, info = step(env, (0.0, 0.0))
    assert reward == -0.25 and terminated and info["min_distance"] == pytest.approx(-0.1)


# -- timeouts ---------------------------------------------------------------------------------


@pytest.mark.parametrize("mode, steps, end_time", [("substeps", 200, 50.0),
                                                   ("lookahead", 197, 49.25)])
def test_timeout(mode, steps, end_time):
    """substeps: truncated once t >= 50 s; lookahead: the step that starts at t >= 49 s
    is a timeout with reward 0 (the reference training env)."""
    env = socialzoo.parallel_env(n_humans=0, reward_mode=mode)
    env.reset(seed=0)
    count = 0
    while env.agents and count < 300:
        reward, terminated, truncated, info = step(env, (0.0, 0.0))
        count += 1
        assert info["outcome"] == ("running" if env.agents else "timeout")
    assert count == steps
    assert truncated and not terminated and reward == 0.0
    assert info["outcome"] == "timeout" and info["time"] == end_time
    assert info["discounted_return"] == 0.0


def _reach_goal_on_step(mode: str, k: int, **options):
    """Stand still k - 1 steps, then cover the last 0.5 m to the goal at 1 m/s."""
    env = scene(mode, robot=(0.0, 6.0), **options)
    for _ in range(k - 1):
        out = step(env, (0.0, 0.0))
        if not env.agents:
            return env, out
    env.core.robot.position[0] = (0.0, 6.5)
    return env, step(env, (0.0, 1.0))


def test_goal_on_the_last_step():
    """time_limit 2 s: the substeps mode runs 8 steps and a goal on the 8th still counts;
    the look-ahead mode's 5th step (starting at t = 1 s = limit - 1 s) is a timeout
    with reward 0 even though the action reaches the goal."""
    _, (reward, terminated, truncated, info) = _reach_goal_on_step("substeps", 8, time_limit=2.0)
    assert (reward, terminated, truncated, info["outcome"]) == (1.0, True, False, "success")
    env, (reward, terminated, truncated, info) = _reach_goal_on_step("lookahead", 5,
                                                                      time_limit=2.0)
    assert (reward, terminated, truncated, info["outcome"]) == (0.0, False, True, "timeout")
    assert np.linalg.norm(env.core.robot.position[0] - (0.0, 7.0)) < 0.3  # it did arrive
    _, (reward, _, truncated, info) = _reach_goal_on_step("lookahead", 4, time_limit=2.0)
    assert (reward, truncated, info["outcome"]) == (1.0, False, "success")


# -- reward helpers -------------------------------------------------------------------------


def test_closest_approach():
    p = np.array([[1.0, 0.0], [3.0, 4.0], [1.0, 1.0], [1.0, 0.0], [-1.0, 0.5], [2.0, 0.0]])
    v = np.array([[-8.0, 0.0], [0.0, 0.0], [-4.0, 0.0], [1.0, 0.0], [8.0, 0.0], [-4.0, 0.0]])
    expected = [0.0, 5.0, 1.0, 1.0, 0.5, 1.0]
    np.testing.assert_allclose(closest_approach(p, v, 0.25), expected, atol=1e-15)
    batched = closest_approach(p.reshape(2, 3, 2), v.reshape(2, 3, 2), 0.25)
    np.testing.assert_allclose(batched, np.reshape(expected, (2, 3)), atol=1e-15)


def test_lookahead_min_distance():
    robot_p, robot_v = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    humans_p = np.array([[[1.0, 0.0], [0.0, 3.0]]])
    humans_v = np.array([[[0.0, 0.0], [0.0, -1.0]]])
    d = lookahead_min_distance(robot_p, robot_v, humans_p, humans_v, np.array([[0.3, 0.5]]),
                               np.array([0.3]), 0.25)
    np.testing.assert_allclose(d, [0.75 - 0.6])
    alone = lookahead_min_distance(robot_p, robot_v, np.zeros((1, 0, 2)), np.zeros((1, 0, 2)),
                                   np.zeros((1, 0)), np.array([0.3]), 0.25)
    assert alone.tolist() == [np.inf]


@pytest.mark.parametrize("overrides", [False, True])
def test_step_reward_table(overrides):
    #                 d_min  reached timed_out collided
    cases = np.array([(0.5, False, False, False),   # nothing
                      (0.1, False, False, False),   # discomfort
                      (0.0, False, False, False),   # touching: discomfort, not collision
                      (-0.1, False, False, True),   # collision
                      (0.5, True, False, False),    # goal
                      (-0.1, True, False, True),    # collision outranks the goal
                      (0.1, False, True, False),    # timeout with discomfort
                      (0.5, True, True, False),     # goal on the timeout step
                      (-0.1, False, True, True)],   # collision on the timeout step
                     dtype=object)
    reward, outcome = step_reward(
        cases[:, 0].astype(float), cases[:, 1].astype(bool), cases[:, 2].astype(bool),
        cases[:, 3].astype(bool), success_reward=1.0, collision_penalty=-0.25,
        discomfort_dist=0.2, discomfort_factor=0.5, robot_step=0.25, timeout_overrides=overrides)
    head_r = [0.0, discomfort(0.1), discomfort(0.0), -0.25, 1.0, -0.25]
    head_o = [NONE, NONE, NONE, COLLISION, SUCCESS, COLLISION]
    if overrides:  # lookahead: the timeout step is reward 0, nothing else looked at
        tail_r, tail_o = [0.0, 0.0, 0.0], [TIMEOUT, TIMEOUT, TIMEOUT]
    else:  # substeps: a timeout only truncates
        tail_r, tail_o = [discomfort(0.1), 1.0, -0.25], [TIMEOUT, SUCCESS, COLLISION]
    np.testing.assert_allclose(reward, head_r + tail_r, atol=1e-15)
    assert outcome.tolist() == head_o + tail_o


def test_reward_constants_are_options():
    env = scene("substeps", robot=(0.0, 0.0), human=(1.0, 0.0), discomfort_dist=0.3,
                discomfort_factor=1.0)
    reward, *_ = step(env, (1.0, 0.0))
    assert reward == pytest.approx((0.15 - 0.3) * 1.0 * DT)
    env = scene("lookahead", robot=(0.0, 6.5), success_reward=10.0)
    assert step(env, (0.0, 1.0))[0] == 10.0
    env = scene("lookahead", robot=(0.0, 0.0), human=(0.8, 0.0), collision_penalty=-1.0)
    assert step(env, (1.0, 0.0))[0] == -1.0


# -- discounted return --------------------------------------------------------------------


@pytest.mark.parametrize("v_max, steps", [(1.0, 55), (0.5, 110)])
def test_discounted_return_of_a_straight_run(v_max, steps):
    """14 m straight at v_max, the goal counting within 0.3 m: reached at step k with
    return gamma_bar^(k-1), gamma_bar = 0.9^(0.25 v_max)."""
    env = socialzoo.parallel_env(n_humans=0, robot_v_max=v_max)
    assert env.config.discount == pytest.approx(0.9 ** (0.25 * v_max))
    env.reset(seed=0)
    k = 0
    while env.agents:
        reward, terminated, _, info = step(env, (0.0, v_max))
        k += 1
    assert k == steps and reward == 1.0 and terminated
    expected = 0.9 ** (0.25 * v_max * (steps - 1))
    assert info["discounted_return"] == pytest.approx(expected, rel=1e-12)
    assert info["socialzoo"]["discounted_return"] == pytest.approx(expected, rel=1e-12)


def test_discounted_return_sums_the_step_rewards():
    """Discomfort on steps 1 to 3, then the goal on step 4."""
    env = scene("lookahead", robot=(0.0, 6.0), human=(0.75, 6.0))
    rewards = []
    for _ in range(3):
        reward, _, _, info = step(env, (0.0, 0.4))  # 0.1 m per step, slowly away
        rewards.append(reward)
    assert rewards[0] == pytest.approx(discomfort(0.15), abs=1e-12)
    assert rewards[1] == pytest.approx(discomfort(math.hypot(0.75, 0.1) - 0.6), abs=1e-12)
    env.core.robot.position[0] = (0.0, 6.6)
    reward, terminated, _, info = step(env, (0.0, 1.0))
    rewards.append(reward)
    assert rewards[0] < 0 and rewards[-1] == 1.0 and terminated
    assert GAMMA_BAR == pytest.approx(math.exp(0.25 * math.log(0.9)))
    expected = sum(GAMMA_BAR ** i * r for i, r in enumerate(rewards))
    assert info["discounted_return"] == pytest.approx(expected, rel=1e-12)
    assert info["socialzoo"]["discounted_return"] == pytest.approx(expected, rel=1e-12)
