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
    robot, humans = core.robot_observation(dtype=np.float32)
    own, seen_robot, others = core.human_observation(np.float32)
    plain = (np.concatenate([robot, humans.reshape(3, -1)], axis=1),
             np.concatenate([own, seen_robot, others.reshape(3, 4, -1)], axis=-1))
    assert fused[0].shape == (3, 9 + 7 * 4) and fused[1].shape == (3, 4, 16 + 7 * 3)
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


@pytest.mark.parametrize("scenario", ["cc", "pt"])
def test_fused_record_equals_the_separate_kernels(scenario):
    """B = 1 recorded cores step and record in one kernel (re-recording the humans after a
    respawn); the plain finish_step + record_step path gives the same step and record."""
    config = EnvConfig(scenario=scenario, n_humans=8, time_limit=20.0)
    fused, plain = SocialNavCore(config, record=True), SocialNavCore(config, record=True)
    plain.recorder.fused = False
    rng = np.random.default_rng(0)
    episodes = 0
    for core in (fused, plain):
        core.reset(0, seed=5)
    while episodes < 3:
        action = rng.uniform(-1.0, 1.0, (1, 2))
        a, b = fused.step(action), plain.step(action)
        for name in ("reward", "terminated", "truncated", "outcome", "min_distance"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(fused.state.position, plain.state.position)
        if a.terminated[0] or a.truncated[0]:
            ra, rb = fused.finished_records[0], plain.finished_records[0]
            for name in ("robot_position", "robot_velocity", "human_position", "rewards",
                         "min_step_distance"):
                np.testing.assert_array_equal(getattr(ra, name), getattr(rb, name))
            assert ra.outcome == rb.outcome
            episodes += 1
            fused.reset(0)
            plain.reset(0)


def test_step_outputs_are_fresh_per_step():
    """Mutating one step's observations, rewards or infos leaves the next step's alone."""
    import socialzoo

    env = socialzoo.parallel_env(n_humans=3)
    env.reset(seed=0)
    obs, rewards, terms, truncs, infos = env.step({"robot": np.zeros(2, np.float32)})
    obs2, rewards2, terms2, truncs2, infos2 = env.step({"robot": np.zeros(2, np.float32)})
    snapshot = copy.deepcopy((obs2, rewards2, terms2, truncs2, infos2))
    for agent_obs in obs.values():
        agent_obs[...] = np.nan
    rewards["human_0"] = 5.0
    terms["robot"] = True
    infos["human_1"]["x"] = 1
    for a, b in zip((obs2, rewards2, terms2, truncs2, infos2), snapshot, strict=True):
        assert repr(a) == repr(b)
    _, rewards3, terms3, _, infos3 = env.step({"robot": np.zeros(2, np.float32)})
    assert rewards3["human_0"] == 0.0 and not terms3["robot"] and infos3["human_1"] == {}


def _rotate_reference(goal, goals, radius, static, position):
    """advance_goal_lists as plain numpy (the definition the kernel replaced)."""
    offset = position - goal
    arrived = (np.hypot(offset[:, 0], offset[:, 1]) <= radius) & ~static
    if arrived.any() and goals.shape[1] > 1:
        lists = goals[arrived]
        goals[arrived] = np.concatenate([lists[:, 1:], lists[:, :1]], axis=1)
        goal[arrived] = goals[arrived, 0]
    return arrived


@pytest.mark.parametrize("k", [1, 2, 3])
def test_goal_list_kernel_is_the_numpy_rule(k):
    rng = np.random.default_rng(k)
    scenario = make_scenario("cc")
    for _ in range(50):
        n = int(rng.integers(0, 12))
        goals = rng.uniform(-7.0, 7.0, (n, k, 2))
        position = goals[:, 0] + rng.uniform(-0.6, 0.6, (n, 2))
        radius = rng.uniform(0.3, 0.5, n)
        static = rng.random(n) < 0.2
        layout = scenario._layout((0.0, -7.0), (0.0, 7.0), position.copy(), goals, radius,
                                  np.ones(n), static=static)
        goal, lists = layout.goal.copy(), layout.goals.copy()
        expected = _rotate_reference(goal, lists, radius, static, position)
        arrived = advance_goal_lists(layout, position)
        np.testing.assert_array_equal(arrived, expected)
        np.testing.assert_array_equal(layout.goal, goal)
        np.testing.assert_array_equal(layout.goals, lists)


def _respawn_reference(scenario, layout, position, velocity):
    """The PT respawn rule as plain numpy, one human at a time (the replaced definition)."""
    respawned = np.zeros(layout.n_humans, dtype=bool)
    due = np.flatnonzero(np.linalg.norm(position - layout.goal, axis=1)
                         <= scenario.respawn_radius)
    spacing = 2.0 * max(float(layout.radius.max()), layout.robot_radius)
    half_h = 0.5 * scenario.lane_height
    for i in due:
        others = np.delete(position[:, 0], i)
        x = float(scenario.respawn_x)
        if others.size:
            x = max(x, float(others.max()) + spacing)
        y = float(np.clip(position[i, 1], -half_h, half_h))
        position[i] = (x, y)
        if velocity is not None:
            velocity[i] = 0.0
        layout.goals[i, :] = (scenario.goal_x, y)
        layout.goal[i] = (scenario.goal_x, y)
        respawned[i] = True
    return respawned


@pytest.mark.parametrize("name", ["pt", "pet"])
@pytest.mark.parametrize("with_velocity", [True, False])
def test_respawn_kernel_is_the_numpy_rule(name, with_velocity):
    """Several humans due at once (each respawn sees the earlier ones), humans off the
    lane's y range, random radii, a NaN position, N = 1."""
    rng = np.random.default_rng(int(with_velocity))
    scenario = make_scenario(name)
    for _ in range(50):
        n = int(rng.integers(1, 15))
        layout = scenario.sample(n, rng, randomize_attributes=bool(rng.random() < 0.5))
        position = np.stack([rng.uniform(-14.0, 9.0, n), rng.uniform(-2.5, 2.5, n)], axis=1)
        if rng.random() < 0.2:
            position[rng.integers(n), 0] = np.nan  # the rearmost x is then NaN: x = respawn_x
        velocity = rng.uniform(-1.0, 1.0, (n, 2)) if with_velocity else None
        ref = layout.copy()
        ref_position = position.copy()
        ref_velocity = None if velocity is None else velocity.copy()
        expected = _respawn_reference(scenario, ref, ref_position, ref_velocity)
        respawned = scenario.update(layout, position, velocity, rng)
        np.testing.assert_array_equal(respawned, expected)
        np.testing.assert_array_equal(position, ref_position)
        np.testing.assert_array_equal(layout.goal, ref.goal)
        np.testing.assert_array_equal(layout.goals, ref.goals)
        if velocity is not None:
            np.testing.assert_array_equal(velocity, ref_velocity)


def _reset_agents_reference(state, crowd, mask):
    """CrowdState.reset_agents as plain numpy (the definition the kernel replaced), with the
    simulator's C-library atan2: numpy's arctan2 differs in the last bit on AVX-512 hosts
    (socialzoo.sim.libm)."""
    from socialzoo.sim.libm import atan2

    to_goal = state.goal[crowd, mask] - state.position[crowd, mask]
    state.velocity[crowd, mask] = 0.0
    state.body_velocity[crowd, mask] = 0.0
    state.angular_velocity[crowd, mask] = 0.0
    state.heading[crowd, mask] = atan2(to_goal[:, 1], to_goal[:, 0])


@pytest.mark.parametrize("seed", range(5))
def test_reset_agents_is_the_numpy_rule(seed):
    from socialzoo.sim import CrowdState

    rng = np.random.default_rng(seed)
    b, n = 3, 9
    state = CrowdState(
        position=rng.normal(size=(b, n, 2)) * 5, velocity=rng.normal(size=(b, n, 2)),
        heading=rng.uniform(-3, 3, (b, n)), angular_velocity=rng.normal(size=(b, n)),
        body_velocity=rng.normal(size=(b, n, 2)), goal=rng.normal(size=(b, n, 2)) * 5,
        radius=np.full((b, n), 0.3), v_max=np.ones((b, n)))
    reference = state.copy()
    for crowd in range(b):
        mask = rng.random(n) < 0.4
        state.reset_agents(crowd, mask)
        _reset_agents_reference(reference, crowd, mask)
    for key, value in state.__dict__.items():
        np.testing.assert_array_equal(value, reference.__dict__[key], err_msg=key)


@pytest.mark.parametrize("model", ["sfm", "hsfm", "orca"])
@pytest.mark.parametrize("scenario", ["cc", "ccso"])
def test_prepared_stepper_equals_model_advance(model, scenario):
    """The env's cached stepper (rebuilt when a reset brings new obstacles) moves the crowd
    exactly as a fresh ``model.advance`` of the same state would."""
    from socialzoo.sim import RobotState

    config = EnvConfig(scenario=scenario, human_model=model, n_humans=5)
    core = SocialNavCore(config)
    velocity = np.array([[0.6, 0.2]])
    for episode in range(3):
        core.reset(0, seed=episode)
        for _ in range(8):
            if core.needs_reset[0]:
                break
            state, r = core.state.copy(), core.robot
            robot = RobotState(r.position.copy(), velocity.copy(), r.radius.copy(),
                               r.visible.copy())
            expected = core.model.advance(state, config.substeps, config.human_dt,
                                          core.obstacles[0], robot=robot)
            result = core.step(velocity)
            np.testing.assert_array_equal(result.min_distance, expected)
            # CC's rules only rotate goals: the humans are where the substeps left them
            np.testing.assert_array_equal(core.state.position, state.position)
            np.testing.assert_array_equal(core.state.velocity, state.velocity)
            np.testing.assert_array_equal(core.robot.position, robot.position)
    assert core._stepper_key[2] is core.obstacles[0]
