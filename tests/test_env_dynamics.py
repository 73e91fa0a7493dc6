"""Dynamics seen through the environment: seeding, scenario geometry and rules, robot
visibility, externally driven humans and the robot's action options."""

from __future__ import annotations

import math

import numpy as np
import pytest

import socialzoo
from socialzoo.envs import (
    AGENT_FEATURES,
    HUMAN_SELF_FEATURES,
    discrete_action_set,
    split_human_observation,
    split_robot_observation,
)
from socialzoo.policies import ScriptedHuman
from socialzoo.sim import MODELS

ALL_MODELS = ["sfm", "hsfm", "hsfm_original", "orca"]
SELF = {f: i for i, f in enumerate(HUMAN_SELF_FEATURES)}
SEEN = {f: i for i, f in enumerate(AGENT_FEATURES)}
NOISE_DIAG = 0.5 * math.sqrt(2.0)  # largest norm of the CC start noise


def need_model(model: str) -> None:
    if model not in MODELS:
        pytest.skip(f"motion model {model!r} is not registered")


def humans(env) -> list[str]:
    return [a for a in env.possible_agents if a != "robot"]


def robot_view(obs) -> dict:
    """``{"robot": [9], "humans": [N, 7]}``: the structured view of the robot's flat vector."""
    return split_robot_observation(obs["robot"])


def human_view(obs, agent: str) -> dict:
    """``{"self": [10], "robot": [6], "others": [N-1, 7]}`` of ``agent``'s flat vector."""
    return split_human_observation(obs[agent])


def run_episode(env, seed: int, robot_actions, human_actions=None, max_steps: int = 400):
    """Reset with ``seed`` and step until the end; returns per-step arrays of the true
    crowd positions, the robot observations, the rewards and the final info."""
    obs, _ = env.reset(seed=seed)
    positions = [env.core.state.position[0].copy()]
    robot_obs = [obs["robot"].copy()]
    rewards, info = [], None
    for k in range(max_steps):
        actions = {"robot": robot_actions(k, obs)}
        if human_actions is not None:
            actions.update(human_actions(k, obs))
        obs, rew, _, _, infos = env.step(actions)
        positions.append(env.core.state.position[0].copy())
        robot_obs.append(obs["robot"].copy())
        rewards.append([rew[a] for a in env.possible_agents])
        info = infos["robot"]
        if not env.agents:
            break
    return np.array(positions), np.array(robot_obs), np.array(rewards), info


def straight_up(k, obs):
    return np.array([0.0, 1.0], np.float32)


def random_robot(seed: int):
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (400, 2)).astype(np.float32)
    return lambda k, obs: actions[k]


# -- seeding ---------------------------------------------------------------------------------


@pytest.mark.parametrize("model", ALL_MODELS)
def test_same_seed_same_episode(model):
    need_model(model)
    env = socialzoo.parallel_env(scenario="cc", human_model=model, n_humans=4, time_limit=6.0)
    first = run_episode(env, 11, random_robot(0))
    run_episode(env, 99, random_robot(1))  # the env is reused in between
    again = run_episode(socialzoo.parallel_env(scenario="cc", human_model=model, n_humans=4,
                                               time_limit=6.0), 11, random_robot(0))
    for a, b in zip(first[:3], again[:3], strict=True):
        np.testing.assert_array_equal(a, b)
    for key in ("outcome", "time", "discounted_return"):
        assert first[3][key] == again[3][key]
    other = run_episode(env, 12, random_robot(0))
    assert not np.array_equal(first[0][0], other[0][0])


@pytest.mark.parametrize("scenario", ["pt", "cn", "hs", "ccso"])
def test_same_seed_same_episode_with_scenario_rules(scenario):
    """Respawns (PT), random new goals (CN), the CC/PT draw (HS), obstacles (CCSO)."""
    make = lambda: socialzoo.parallel_env(scenario=scenario, human_model="sfm",  # noqa: E731
                                          n_humans=5, robot_visible=False, time_limit=8.0)
    a = run_episode(make(), 5, lambda k, o: np.zeros(2, np.float32))
    b = run_episode(make(), 5, lambda k, o: np.zeros(2, np.float32))
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


def test_unseeded_resets_continue_the_stream():
    env = socialzoo.parallel_env(n_humans=4)
    first, _ = env.reset(seed=3)
    second, _ = env.reset()
    third, _ = env.reset()
    assert not np.array_equal(robot_view(first)["humans"], robot_view(second)["humans"])
    assert not np.array_equal(robot_view(second)["humans"], robot_view(third)["humans"])
    again, _ = socialzoo.parallel_env(n_humans=4).reset(seed=3)
    np.testing.assert_array_equal(robot_view(first)["humans"], robot_view(again)["humans"])
    env.reset(seed=3)
    np.testing.assert_array_equal(robot_view(env.reset()[0])["humans"],
                                  robot_view(second)["humans"])


# -- scenario geometry through the env --------------------------------------------------------

ROBOT_ROUTES = {
    "cc": ((0.0, -7.0), (0.0, 7.0)),
    "pt": ((-6.0, 0.0), (6.0, 0.0)),
    "pet": ((0.0, 7.0), (0.0, -7.0)),
    "rc": ((6.0, 0.0), (-8.0, 0.0)),
    "cn": ((0.0, -7.0), (0.0, 7.0)),
    "ccso": ((0.0, -7.0), (0.0, 7.0)),
}


@pytest.mark.parametrize("scenario", sorted(ROBOT_ROUTES))
def test_robot_start_and_goal(scenario):
    start, goal = ROBOT_ROUTES[scenario]
    env = socialzoo.parallel_env(scenario=scenario, n_humans=5)
    for seed in (0, 1):
        robot = robot_view(env.reset(seed=seed)[0])["robot"]
        np.testing.assert_allclose(robot[0:2], start)
        np.testing.assert_array_equal(robot[2:4], [0.0, 0.0])
        np.testing.assert_allclose(robot[4:6], goal)
        assert robot[8] == pytest.approx(math.atan2(goal[1] - start[1], goal[0] - start[0]))


def test_hs_draws_cc_or_pt_per_episode():
    env = socialzoo.parallel_env(scenario="hs", n_humans=5)
    seen = {}
    for seed in range(16):
        robot = robot_view(env.reset(seed=seed)[0])["robot"]
        kind = env.core.layouts[0].scenario
        np.testing.assert_allclose(robot[0:2], ROBOT_ROUTES[kind][0])
        np.testing.assert_allclose(robot[4:6], ROBOT_ROUTES[kind][1])
        seen[kind] = seen.get(kind, 0) + 1
    assert set(seen) == {"cc", "pt"}


def _own(obs, env) -> np.ndarray:
    return np.stack([human_view(obs, h)["self"] for h in humans(env)]).astype(np.float64)


@pytest.mark.parametrize("scenario", ["cc", "ccso"])
def test_cc_humans_start_on_the_circle_heading_to_the_opposite_point(scenario):
    env = socialzoo.parallel_env(scenario=scenario, n_humans=8, obs_dtype="float64")
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        own = _own(obs, env)
        p, g = own[:, [SELF["px"], SELF["py"]]], own[:, [SELF["gx"], SELF["gy"]]]
        norm = np.linalg.norm(p, axis=1)
        assert np.all(np.abs(norm - 7.0) <= NOISE_DIAG + 1e-9)
        np.testing.assert_allclose(g, -p)
        gap = np.linalg.norm(p[:, None] - p[None], axis=2) + np.eye(len(p)) * 99
        assert gap.min() >= 0.3 + 0.3 + 0.2 - 1e-9
        heading = own[:, SELF["heading"]]
        np.testing.assert_allclose(np.cos(heading), -p[:, 0] / norm, atol=1e-12)
        np.testing.assert_allclose(np.sin(heading), -p[:, 1] / norm, atol=1e-12)


@pytest.mark.parametrize("scenario", ["pt", "pet"])
def test_traffic_humans_in_the_lane_walking_in_minus_x(scenario):
    env = socialzoo.parallel_env(scenario=scenario, n_humans=10, obs_dtype="float64")
    lo, hi = (-6.7, 6.7) if scenario == "pt" else (-6.0, 8.0)
    for seed in range(3):
        own = _own(env.reset(seed=seed)[0], env)
        x, y = own[:, SELF["px"]], own[:, SELF["py"]]
        assert np.all((x >= lo - 1e-9) & (x <= hi + 1e-9))
        assert np.all(np.abs(y) <= 1.5)
        np.testing.assert_array_equal(own[:, SELF["gx"]], -10.0)
        np.testing.assert_array_equal(own[:, SELF["gy"]], y)


def test_pt_humans_respawn_behind_the_crowd_at_their_height():
    env = socialzoo.parallel_env(scenario="pt", n_humans=5, human_model="sfm",
                                 obs_dtype="float64")
    obs, _ = env.reset(seed=0)
    prev = _own(obs, env)
    respawns = 0
    for k in range(60):
        # the robot steps out of the lane (y = -3) and waits there
        action = np.array([0.0, -1.0]) if k < 12 else np.zeros(2)
        obs, _, terminations, truncations, infos = env.step({"robot": action})
        assert env.agents == env.possible_agents, infos["robot"]["outcome"]
        own = _own(obs, env)
        x, y = own[:, SELF["px"]], own[:, SELF["py"]]
        for i in np.flatnonzero(x - prev[:, SELF["px"]] > 5.0):
            respawns += 1
            assert prev[i, SELF["px"]] <= -7.0 + 0.25  # it came within 3 m of x = -10
            others = np.delete(x, i)
            assert x[i] >= max(7.0, others.max() + 0.6) - 1e-9
            assert abs(y[i] - prev[i, SELF["py"]]) < 0.25  # the same height (one step's drift)
            np.testing.assert_array_equal(own[i, [SELF["gx"], SELF["gy"]]], [-10.0, y[i]])
            np.testing.assert_array_equal(own[i, [SELF["vx"], SELF["vy"]]], [0.0, 0.0])
        assert np.all(x > -7.0 - 1e-9)  # nobody walks past the respawn line
        prev = own
    assert respawns >= 3
    assert not any(terminations.values()) and not any(truncations.values())


@pytest.mark.parametrize("model", ["sfm", "orca"])
def test_rc_humans_stay_at_their_spots(model):
    """RC humans keep their start as goal. ORCA ones stand still; force-model ones are
    nudged by their neighbours' tangential term (C e^{x/D}, not scaled by the relative
    velocity in the reference) until the desired force, off within their radius of the
    goal, pulls them back: they wander at most about one radius."""
    need_model(model)
    env = socialzoo.parallel_env(scenario="rc", n_humans=10, human_model=model,
                                 robot_visible=False)
    env.reset(seed=2)
    start = env.core.state.position[0].copy()
    assert np.all(np.abs(start) <= 7.0)
    np.testing.assert_array_equal(env.core.state.goal[0], start)
    drift = 0.0
    for _ in range(40):
        env.step({"robot": np.zeros(2)})
        drift = max(drift, np.linalg.norm(env.core.state.position[0] - start, axis=1).max())
    np.testing.assert_array_equal(env.core.state.goal[0], start)
    assert drift < (1e-12 if model == "orca" else 0.4)


def test_cn_humans_chase_goals_on_the_circle_near_their_angle():
    env = socialzoo.parallel_env(scenario="cn", n_humans=8, obs_dtype="float64")
    for seed in range(3):
        own = _own(env.reset(seed=seed)[0], env)
        p, g = own[:, [SELF["px"], SELF["py"]]], own[:, [SELF["gx"], SELF["gy"]]]
        assert np.all(np.linalg.norm(p, axis=1) <= 7.0 + 1e-9)
        np.testing.assert_allclose(np.linalg.norm(g, axis=1), 7.0)
        turn = np.angle(np.exp(1j * (np.arctan2(g[:, 1], g[:, 0]) - np.arctan2(p[:, 1], p[:, 0]))))
        assert np.all(np.abs(turn) <= math.pi / 4 + 1e-9)
    goal = env.core.state.goal[0].copy()
    new_goals = 0
    for _ in range(60):  # on arrival a human gets a new goal inside the r = 7 m circle
        env.step({"robot": np.zeros(2)})
        now = env.core.state.goal[0]
        new_goals += int(np.any(now != goal, axis=1).sum())
        assert np.all(np.linalg.norm(now, axis=1) <= 7.0 + 1e-9)
        goal = now.copy()
    assert new_goals >= 3
    assert env.agents == env.possible_agents  # humans never end the episode


def test_randomized_attributes_reach_the_crowd_and_the_observations():
    env = socialzoo.parallel_env(n_humans=12, randomize_attributes=True, obs_dtype="float64")
    obs, _ = env.reset(seed=0)
    own = _own(obs, env)
    radius, v_max = own[:, SELF["radius"]], own[:, SELF["v_max"]]
    assert np.all((radius >= 0.3) & (radius <= 0.5)) and np.ptp(radius) > 0.05
    assert np.all((v_max >= 0.5) & (v_max <= 1.5)) and np.ptp(v_max) > 0.2
    np.testing.assert_array_equal(robot_view(obs)["humans"][:, SEEN["radius"]], radius)
    for _ in range(12):
        obs, *_ = env.step({"robot": np.zeros(2)})
    speed = np.linalg.norm(_own(obs, env)[:, [SELF["vx"], SELF["vy"]]], axis=1)
    assert np.all(speed <= v_max + 1e-9)  # each human is capped at its own v0


def test_ccso_has_three_disjoint_static_discs_the_crowd_avoids():
    env = socialzoo.parallel_env(scenario="ccso", n_humans=6, human_model="sfm",
                                 robot_visible=False)
    for seed in range(3):
        env.reset(seed=seed)
        discs = env.core.layouts[0].obstacles
        assert len(discs) == 3 and all(d["type"] == "circle" for d in discs)
        c = np.array([d["center"] for d in discs])
        r = np.array([d["radius"] for d in discs])
        assert np.all((r >= 0.8) & (r <= 1.2))
        assert np.all(np.abs(np.linalg.norm(c, axis=1) - 4.0) <= 0.1 * math.sqrt(2) + 1e-9)
        gap = np.linalg.norm(c[:, None] - c[None], axis=2) - r[:, None] - r[None]
        assert np.all(gap[~np.eye(3, dtype=bool)] > 0.0)
        assert len(env.core.obstacles[0]) == 3  # handed to the motion model
        worst = np.inf
        for _ in range(40):
            env.step({"robot": np.zeros(2)})
            p = env.core.state.position[0]
            d = np.linalg.norm(p[:, None] - c[None], axis=2) - r[None] - 0.3
            worst = min(worst, d.min())
        assert worst > -0.05  # the obstacle force keeps the humans out of the discs


def test_ccso_robot_driving_into_a_disc_collides():
    env = socialzoo.parallel_env(scenario="ccso", n_humans=0)
    obs, _ = env.reset(seed=0)
    discs = env.core.layouts[0].obstacles
    start = robot_view(obs)["robot"][:2].astype(np.float64)
    nearest = min(discs, key=lambda d: np.linalg.norm(np.asarray(d["center"]) - start))
    heading = np.asarray(nearest["center"]) - start
    action = (heading / np.linalg.norm(heading)).astype(np.float32)
    gap = np.linalg.norm(heading) - nearest["radius"] - 0.3
    steps = 0
    while env.agents:
        _, rewards, terminations, _, infos = env.step({"robot": action})
        steps += 1
    assert infos["robot"]["outcome"] == "collision" and terminations["robot"]
    assert rewards["robot"] == -0.25
    assert steps == math.ceil(gap / 0.25)  # the step during which the robot touches it


# -- visibility ---------------------------------------------------------------------------


@pytest.mark.parametrize("model", ALL_MODELS)
def test_visible_robot_changes_the_crowd(model):
    """The robot walks through the CC crowd: a visible robot is avoided, an invisible one
    is walked into (the same seed, the same robot actions)."""
    need_model(model)
    runs = []
    for visible in (True, False):
        env = socialzoo.parallel_env(scenario="cc", human_model=model, n_humans=5,
                                     robot_visible=visible)
        runs.append(run_episode(env, 1, lambda k, o: np.array([0.0, 0.8], np.float32),
                                max_steps=40))
    (seen, *_, seen_info), (unseen, *_, unseen_info) = runs
    n = min(len(seen), len(unseen))
    assert n > 25
    np.testing.assert_array_equal(seen[0], unseen[0])
    assert np.abs(seen[:n] - unseen[:n]).max() > 0.2
    assert seen_info["outcome"] != "collision"
    assert unseen_info["outcome"] == "collision"


@pytest.mark.parametrize("model", ALL_MODELS)
def test_invisible_robot_does_not_affect_the_crowd(model):
    need_model(model)
    env = socialzoo.parallel_env(scenario="cc", human_model=model, n_humans=5,
                                 robot_visible=False)
    a = run_episode(env, 1, straight_up, max_steps=24)[0]
    b = run_episode(env, 1, lambda k, o: np.array([0.7, 0.2], np.float32), max_steps=24)[0]
    n = min(len(a), len(b))
    assert n > 20
    np.testing.assert_array_equal(a[:n], b[:n])


def test_humans_see_the_robot_only_when_visible():
    for visible in (True, False):
        env = socialzoo.parallel_env(n_humans=3, robot_visible=visible, obs_dtype="float64")
        env.reset(seed=0)
        obs, *_ = env.step({"robot": np.array([0.0, 0.5])})
        seen = np.stack([human_view(obs, h)["robot"] for h in humans(env)])
        if visible:
            expected = [*env.core.robot.position[0], 0.0, 0.5, 0.3, 1.0]
            np.testing.assert_array_equal(seen, np.tile(expected, (3, 1)))
        else:
            np.testing.assert_array_equal(seen, 0.0)


# -- externally driven humans ----------------------------------------------------------------


def test_constant_external_action_is_tracked_by_sfm():
    """One SFM human alone: dv/dt = (v_cmd - v)/tau, so after k substeps of dt
    v_k = v_cmd (1 - (1 - dt/tau)^k) and p_k = p_0 + sum_{j<k} v_j dt (explicit Euler)."""
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=1,
                                 robot_visible=False, obs_dtype="float64")
    obs, _ = env.reset(seed=2)
    p0 = human_view(obs, "human_0")["self"][:2].copy()
    goal = human_view(obs, "human_0")["self"][[SELF["gx"], SELF["gy"]]]
    cmd = np.array([0.3, -0.5])
    assert abs(np.dot(cmd, goal - p0)) / np.linalg.norm(goal - p0) < 0.59  # not the goal way
    decay = 1.0 - 0.01 / 0.5
    for step in range(1, 17):
        obs, rewards, *_ = env.step({"robot": np.zeros(2), "human_0": cmd})
        k = 25 * step
        v = cmd * (1.0 - decay ** k)
        p = p0 + cmd * 0.01 * (k - (1.0 - decay ** k) / (1.0 - decay))
        np.testing.assert_allclose(human_view(obs, "human_0")["self"][2:4], v, atol=1e-9)
        np.testing.assert_allclose(human_view(obs, "human_0")["self"][0:2], p, atol=1e-9)
    # converged after 4 s
    assert np.linalg.norm(human_view(obs, "human_0")["self"][2:4] - cmd) < 1e-3
    assert rewards["human_0"] != 0.0  # an externally driven human gets a reward


@pytest.mark.parametrize("model", ["hsfm", "hsfm_original", "orca"])
def test_constant_external_action_is_tracked_by_the_other_models(model):
    need_model(model)
    env = socialzoo.parallel_env(scenario="cc", human_model=model, n_humans=1,
                                 robot_visible=False, obs_dtype="float64")
    obs, _ = env.reset(seed=2)
    cmd = np.array([0.3, -0.5])
    for _ in range(16):
        obs, *_ = env.step({"robot": np.zeros(2), "human_0": cmd})
    assert np.linalg.norm(human_view(obs, "human_0")["self"][2:4] - cmd) < 0.02


def test_external_human_next_to_scripted_ones():
    """Driving one human from outside leaves the others scripted, reward 0."""
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=3,
                                 robot_visible=False, obs_dtype="float64")
    obs, _ = env.reset(seed=4)
    cmd = np.array([0.0, 0.0])
    start = human_view(obs, "human_1")["self"][:2].copy()
    for _ in range(8):
        obs, rewards, *_ = env.step({"robot": np.zeros(2), "human_1": cmd})
        assert rewards["human_0"] == rewards["human_2"] == 0.0
    # told to stand still, human_1 stays (within what its neighbours' forces push it)
    assert np.linalg.norm(human_view(obs, "human_1")["self"][:2] - start) < 0.05
    for h in ("human_0", "human_2"):
        assert np.linalg.norm(human_view(obs, h)["self"][2:4]) > 0.9  # walking to their goals


def test_external_human_reward_is_its_progress():
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=2,
                                 robot_visible=False, obs_dtype="float64",
                                 external_humans=["human_1"])
    obs, _ = env.reset(seed=6)
    own = human_view(obs, "human_1")["self"]
    to_goal = own[[SELF["gx"], SELF["gy"]]] - own[:2]
    action = to_goal / np.linalg.norm(to_goal)
    before = np.linalg.norm(to_goal)
    obs, rewards, *_ = env.step({"robot": np.zeros(2), "human_1": action})
    after = np.linalg.norm(human_view(obs, "human_1")["self"][[SELF["gx"], SELF["gy"]]]
                           - human_view(obs, "human_1")["self"][:2])
    assert rewards["human_1"] == pytest.approx(before - after, abs=1e-12)
    assert rewards["human_1"] > 0.05
    assert rewards["human_0"] == 0.0


def test_external_humans_option_requires_actions():
    env = socialzoo.parallel_env(n_humans=3, external_humans=["human_1"])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="human_1"):
        env.step({"robot": np.zeros(2)})
    with pytest.raises(ValueError, match="human_1"):
        env.step({"robot": np.zeros(2), "human_0": np.zeros(2)})
    env.step({"robot": np.zeros(2), "human_1": np.zeros(2)})  # accepted
    assert env.agents == env.possible_agents
    one = socialzoo.parallel_env(n_humans=3, external_humans="human_2")  # a single name
    assert one.config.external_humans == ("human_2",)


@pytest.mark.parametrize("model", ALL_MODELS)
def test_scripted_human_policy_reproduces_the_default_crowd(model):
    need_model(model)
    policy = ScriptedHuman(model)
    make = lambda: socialzoo.parallel_env(scenario="cc", human_model=model,  # noqa: E731
                                          n_humans=5, time_limit=10.0)
    default = run_episode(make(), 7, straight_up)
    explicit = run_episode(make(), 7, straight_up,
                           lambda k, obs: {h: policy(obs[h]) for h in obs if h != "robot"})
    np.testing.assert_array_equal(default[0], explicit[0])
    np.testing.assert_array_equal(default[2][:, 0], explicit[2][:, 0])


def _self_features(goal, radius=0.3, v_max=1.2) -> dict:
    own = np.zeros(len(HUMAN_SELF_FEATURES))
    own[[SELF["gx"], SELF["gy"]]] = goal
    own[SELF["radius"]], own[SELF["v_max"]] = radius, v_max
    return {"self": own}


@pytest.mark.parametrize("model", ["sfm", "hsfm", "hsfm_original"])
def test_scripted_intent_of_the_force_models(model):
    """v0 e_goal, and nothing within the human's radius of its goal."""
    policy = ScriptedHuman(model)
    np.testing.assert_allclose(policy(_self_features((3.0, 4.0))), [0.72, 0.96], rtol=1e-6)
    np.testing.assert_allclose(policy(_self_features((0.3, 0.4))), [0.72, 0.96], rtol=1e-6)
    np.testing.assert_array_equal(policy(_self_features((0.1, 0.2))), [0.0, 0.0])


def test_scripted_intent_of_orca():
    """The reference's ORCA preferred velocity: the unit vector to the goal (not scaled
    by v0), the raw offset when closer than 1 m (spec "ORCA")."""
    need_model("orca")
    policy = ScriptedHuman("orca")
    np.testing.assert_allclose(policy(_self_features((3.0, 4.0))), [0.6, 0.8], rtol=1e-6)
    np.testing.assert_allclose(policy(_self_features((0.3, 0.4))), [0.3, 0.4], rtol=1e-6)
    scaled = ScriptedHuman("orca", {"pref_speed": "v_max"})
    np.testing.assert_allclose(scaled(_self_features((3.0, 4.0))), [0.72, 0.96], rtol=1e-6)


# -- robot kinematics and action options ---------------------------------------------------


def _robot(obs) -> np.ndarray:
    return np.asarray(robot_view(obs)["robot"], dtype=np.float64)


def test_holonomic_action_is_a_velocity_clipped_to_v_max():
    env = socialzoo.parallel_env(n_humans=0, obs_dtype="float64")
    r0 = _robot(env.reset(seed=0)[0])
    r1 = _robot(env.step({"robot": np.array([3.0, 4.0])})[0])
    np.testing.assert_allclose(r1[2:4], [0.6, 0.8])
    np.testing.assert_allclose(r1[:2] - r0[:2], [0.15, 0.2], atol=1e-12)
    assert r1[8] == pytest.approx(math.atan2(0.8, 0.6))
    r2 = _robot(env.step({"robot": np.array([-0.3, 0.0])})[0])  # below v_max: unchanged
    np.testing.assert_allclose(r2[:2] - r1[:2], [-0.075, 0.0], atol=1e-12)
    assert r2[8] == pytest.approx(math.pi)
    r3 = _robot(env.step({"robot": np.zeros(2)})[0])
    np.testing.assert_array_equal(r3[:2], r2[:2])
    assert r3[8] == r2[8]  # standing still keeps the heading


def test_unicycle_turns_then_drives():
    env = socialzoo.parallel_env(n_humans=0, robot_kinematics="unicycle", obs_dtype="float64")
    r0 = _robot(env.reset(seed=0)[0])
    assert r0[8] == pytest.approx(math.pi / 2)  # facing the goal
    r1 = _robot(env.step({"robot": np.array([0.5, math.pi])})[0])
    heading = math.pi / 2 + math.pi * 0.25
    assert r1[8] == pytest.approx(heading)
    np.testing.assert_allclose(r1[:2] - r0[:2], 0.125 * np.array([math.cos(heading),
                                                                   math.sin(heading)]), atol=1e-12)
    np.testing.assert_allclose(r1[2:4], 0.5 * np.array([math.cos(heading), math.sin(heading)]))
    r2 = _robot(env.step({"robot": np.array([5.0, 10.0])})[0])  # clipped to v_max, omega_max
    heading += math.pi * 0.25
    assert abs(r2[8]) == pytest.approx(math.pi)  # wrapped into [-pi, pi)
    np.testing.assert_allclose(r2[:2] - r1[:2], 0.25 * np.array([math.cos(heading),
                                                                  math.sin(heading)]), atol=1e-12)
    r3 = _robot(env.step({"robot": np.array([-1.0, 0.0])})[0])  # reverse: back where it was
    np.testing.assert_allclose(r3[:2], r1[:2], atol=1e-12)
    assert r3[8] == r2[8]


def test_discrete_actions_are_the_reference_set():
    speeds = (np.exp((np.arange(5) + 1) / 5) - 1) / (np.e - 1)
    table = discrete_action_set(1.0)
    assert table.shape == (81, 2)
    np.testing.assert_array_equal(table[0], [0.0, 0.0])
    for k in range(16):
        for i in range(5):
            angle = 2 * math.pi * k / 16
            np.testing.assert_allclose(table[1 + 5 * k + i],
                                       speeds[i] * np.array([math.cos(angle), math.sin(angle)]),
                                       atol=1e-15)
    assert speeds[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(discrete_action_set(0.5), 0.5 * table)
    env = socialzoo.parallel_env(n_humans=0, action_type="discrete", obs_dtype="float64")
    prev = _robot(env.reset(seed=0)[0])
    headings = {1 + 5 * 4 + 4: math.pi / 2, 0: math.pi / 2, 1 + 5 * 3 + 1: 3 * math.pi / 8,
                80: -math.pi / 8}
    for index, heading in headings.items():
        now = _robot(env.step({"robot": np.int64(index)})[0])
        np.testing.assert_allclose(now[2:4], table[index], atol=1e-15)
        np.testing.assert_allclose(now[:2] - prev[:2], 0.25 * table[index], atol=1e-12)
        assert now[8] == pytest.approx(heading)  # the heading follows the motion, as holonomic
        prev = now


def test_robot_moves_with_the_substeps():
    """The robot moves p += u dt every substep: its closest approach to a human it
    passes is seen at the substep level (min_distance in the infos)."""
    env = socialzoo.parallel_env(n_humans=1, human_model="sfm", robot_visible=False,
                                 obs_dtype="float64")
    env.reset(seed=0)
    core = env.core
    core.robot.position[0] = (-0.125, 0.0)
    core.state.position[0, 0] = (0.0, 0.9)  # the robot passes under it at x = 0, mid-step
    core.state.goal[0, 0] = (0.0, 0.9)
    core.layouts[0].goals[0, :] = (0.0, 0.9)
    core.layouts[0].goal[0] = (0.0, 0.9)
    _, _, _, _, infos = env.step({"robot": np.array([1.0, 0.0]), "human_0": np.zeros(2)})
    ends = math.hypot(0.125, 0.9) - 0.6  # the surface distance at both ends of the step
    closest = math.hypot(0.005, 0.9) - 0.6  # substeps 12 and 13 straddle x = 0
    assert ends - closest > 0.008
    assert infos["robot"]["min_distance"] == pytest.approx(closest, abs=1e-9)
    np.testing.assert_allclose(core.robot.position[0], (0.125, 0.0), atol=1e-12)
    assert np.all(np.abs(core.state.position[0, 0] - (0.0, 0.9)) < 1e-12)
