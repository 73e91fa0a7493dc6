"""The environment through its public APIs: PettingZoo (parallel and AEC), Gymnasium,
the spaces of every agent, the observation layout and the robot-alone case."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test

import socialzoo
from socialzoo.envs import (
    AGENT_FEATURES,
    HUMAN_ROBOT_FEATURES,
    HUMAN_SELF_FEATURES,
    ROBOT_FEATURES,
    SocialNavParallelEnv,
    split_human_observation,
    split_robot_observation,
)

SHORT = {"time_limit": 5.0}  # 20 robot steps per episode keeps the API checkers quick


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("scenario", ["cc", "pt", "ccso"])
def test_parallel_api(scenario):
    parallel_api_test(socialzoo.parallel_env(scenario=scenario, n_humans=3, **SHORT),
                      num_cycles=60)


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("options", [{}, {"action_type": "discrete"},
                                     {"robot_kinematics": "unicycle"}])
def test_aec_api(options):
    env = socialzoo.env(n_humans=3, **SHORT, **options)
    api_test(env, num_cycles=60)
    assert env.unwrapped.possible_agents == ["robot", "human_0", "human_1", "human_2"]


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_parallel_and_aec_api_with_no_humans():
    parallel_api_test(socialzoo.parallel_env(n_humans=0, **SHORT), num_cycles=30)
    api_test(socialzoo.env(n_humans=0, **SHORT), num_cycles=30)


def _check_env_quietly(env: gymnasium.Env) -> None:
    with warnings.catch_warnings():
        # the observation is an unbounded Box (positions and velocities in metres)
        warnings.filterwarnings("ignore", message=".*Box observation space")
        # the unicycle action (v, omega) has its physical bounds, not [-1, 1]
        warnings.filterwarnings("ignore", message=".*symmetric and normalized")
        check_env(env)


@pytest.mark.skipif(not hasattr(__import__("pettingzoo"), "register"),
                    reason="this PettingZoo has no env registry (1.28 on)")
def test_pettingzoo_registry_builds_both_apis():
    import pettingzoo

    env = pettingzoo.make("parallel", socialzoo.ENV_ID, n_humans=3, scenario="cc")
    reference = socialzoo.parallel_env(n_humans=3, scenario="cc")
    obs, _ = env.reset(seed=4)
    expected, _ = reference.reset(seed=4)
    assert env.possible_agents == reference.possible_agents
    np.testing.assert_array_equal(obs["robot"], expected["robot"])
    aec = pettingzoo.make("aec", "socialzoo/SocialNav", n_humans=2)  # the latest version
    assert aec.possible_agents == ["robot", "human_0", "human_1"]
    with pytest.raises(pettingzoo.env_registry.exceptions.PettingZooRegistryError,
                       match="v9"):
        pettingzoo.make("parallel", "socialzoo/SocialNav-v9")


@pytest.mark.parametrize("options", [{}, {"action_type": "discrete"},
                                     {"robot_kinematics": "unicycle", "scenario": "pt"},
                                     {"n_humans": 0}])
def test_gymnasium_check_env(options):
    kwargs = {"n_humans": 3, **SHORT, **options}
    env = gymnasium.make("socialzoo/SocialNav-v0", **kwargs)
    _check_env_quietly(env.unwrapped)
    n = kwargs["n_humans"]
    assert env.observation_space.shape == (len(ROBOT_FEATURES) + n * len(AGENT_FEATURES),)


def test_gym_view_is_the_robot_part_of_the_parallel_env():
    par = socialzoo.parallel_env(n_humans=4, human_model="sfm")
    gym_env = gymnasium.make("socialzoo/SocialNav-v0", n_humans=4, human_model="sfm").unwrapped
    obs, _ = par.reset(seed=21)
    flat, _ = gym_env.reset(seed=21)
    action = np.array([0.2, 0.9], np.float32)
    for _ in range(12):
        np.testing.assert_array_equal(flat, obs["robot"])  # the same flat vector
        obs, rewards, *_ = par.step({"robot": action})
        flat, reward, terminated, truncated, _ = gym_env.step(action)
        assert reward == rewards["robot"]
        assert not (terminated or truncated)


@pytest.mark.parametrize("n", [1, 4])
@pytest.mark.parametrize("obs_dtype", ["float32", "float64"])
def test_spaces_per_agent(n, obs_dtype):
    env = socialzoo.parallel_env(n_humans=n, obs_dtype=obs_dtype)
    dtype = np.dtype(obs_dtype)
    assert env.possible_agents == ["robot"] + [f"human_{i}" for i in range(n)]
    robot_space = env.observation_space("robot")
    assert isinstance(robot_space, spaces.Box)
    assert robot_space.shape == (len(ROBOT_FEATURES) + n * len(AGENT_FEATURES),) == (9 + 7 * n,)
    assert robot_space.dtype == dtype
    robot_parts = split_robot_observation(robot_space.sample())
    assert robot_parts["robot"].shape == (len(ROBOT_FEATURES),) == (9,)
    assert robot_parts["humans"].shape == (n, len(AGENT_FEATURES)) == (n, 7)
    assert robot_parts["robot"].dtype == dtype
    robot_action = env.action_space("robot")
    assert isinstance(robot_action, spaces.Box) and robot_action.shape == (2,)
    np.testing.assert_array_equal(robot_action.low, [-1.0, -1.0])
    np.testing.assert_array_equal(robot_action.high, [1.0, 1.0])
    for i in range(n):
        name = f"human_{i}"
        space = env.observation_space(name)
        assert isinstance(space, spaces.Box)
        assert space.shape == (len(HUMAN_SELF_FEATURES) + len(HUMAN_ROBOT_FEATURES)
                               + (n - 1) * len(AGENT_FEATURES),) == (16 + 7 * (n - 1),)
        assert space.dtype == dtype
        parts = split_human_observation(space.sample())
        assert parts["self"].shape == (len(HUMAN_SELF_FEATURES),) == (10,)
        assert parts["robot"].shape == (len(HUMAN_ROBOT_FEATURES),) == (6,)
        assert parts["others"].shape == (n - 1, len(AGENT_FEATURES))
        assert parts["self"].dtype == dtype
        action = env.action_space(name)
        assert isinstance(action, spaces.Box) and action.shape == (2,)
        assert env.observation_space(name) is space  # cached, as PettingZoo recommends
    obs, _ = env.reset(seed=0)
    for agent in env.agents:
        assert env.observation_space(agent).contains(obs[agent]), agent


def test_action_space_options():
    disc = socialzoo.parallel_env(action_type="discrete")
    assert disc.action_space("robot") == spaces.Discrete(81)
    uni = socialzoo.parallel_env(robot_kinematics="unicycle", robot_v_max=0.7,
                                 robot_omega_max=2.0)
    box = uni.action_space("robot")
    np.testing.assert_allclose(box.low, [-0.7, -2.0])
    np.testing.assert_allclose(box.high, [0.7, 2.0])
    rand = socialzoo.parallel_env(randomize_attributes=True)
    np.testing.assert_array_equal(rand.action_space("human_0").high, [1.5, 1.5])


def test_observation_layout_matches_the_state():
    """Every documented feature sits where the feature tuples say (float64, no noise)."""
    n = 4
    env = socialzoo.parallel_env(scenario="cc", n_humans=n, human_model="hsfm",
                                 obs_dtype="float64")
    env.reset(seed=3)
    for _ in range(6):
        obs, *_ = env.step({"robot": np.array([0.3, 0.8])})
    core, s = env.core, env.core.state
    robot_obs = split_robot_observation(obs["robot"])
    robot = dict(zip(ROBOT_FEATURES, robot_obs["robot"], strict=True))
    np.testing.assert_array_equal([robot["px"], robot["py"]], core.robot.position[0])
    np.testing.assert_array_equal([robot["vx"], robot["vy"]], [0.3, 0.8])
    np.testing.assert_array_equal([robot["gx"], robot["gy"]], [0.0, 7.0])
    assert robot["radius"] == 0.3 and robot["v_max"] == 1.0
    assert robot["heading"] == pytest.approx(np.arctan2(0.8, 0.3))
    humans = robot_obs["humans"]
    col = {f: i for i, f in enumerate(AGENT_FEATURES)}
    np.testing.assert_array_equal(humans[:, [col["px"], col["py"]]], s.position[0])
    np.testing.assert_array_equal(humans[:, [col["vx"], col["vy"]]], s.velocity[0])
    np.testing.assert_array_equal(humans[:, col["radius"]], s.radius[0])
    np.testing.assert_array_equal(humans[:, col["heading"]], s.heading[0])
    np.testing.assert_array_equal(humans[:, col["omega"]], s.angular_velocity[0])
    assert np.any(humans[:, col["omega"]] != 0.0)  # HSFM turns: omega is a live feature
    own_col = {f: i for i, f in enumerate(HUMAN_SELF_FEATURES)}
    rob_col = {f: i for i, f in enumerate(HUMAN_ROBOT_FEATURES)}
    for i in range(n):
        o = split_human_observation(obs[f"human_{i}"])
        np.testing.assert_array_equal(o["self"][[own_col["px"], own_col["py"]]], s.position[0, i])
        np.testing.assert_array_equal(o["self"][[own_col["gx"], own_col["gy"]]], s.goal[0, i])
        assert o["self"][own_col["v_max"]] == 1.0
        assert o["self"][own_col["heading"]] == s.heading[0, i]
        np.testing.assert_array_equal(o["robot"][[rob_col["px"], rob_col["py"]]],
                                      core.robot.position[0])
        assert o["robot"][rob_col["visible"]] == 1.0
        others = [j for j in range(n) if j != i]  # every other human, in index order
        np.testing.assert_array_equal(o["others"], humans[others])
    state = env.state()
    assert state.shape == (9 + 10 * n,)
    np.testing.assert_array_equal(state[:9], robot_obs["robot"])
    np.testing.assert_array_equal(
        state[9:].reshape(n, 10),
        np.stack([split_human_observation(obs[f"human_{i}"])["self"] for i in range(n)]))


def test_split_views_share_memory_with_the_flat_vector():
    env = socialzoo.parallel_env(n_humans=3)
    obs, _ = env.reset(seed=0)
    robot = split_robot_observation(obs["robot"])
    assert np.shares_memory(robot["humans"], obs["robot"])
    obs["robot"][9 + 7 + 1] = 123.0  # human 1's py
    obs["robot"][0] = -5.0  # the robot's px
    assert robot["humans"][1, 1] == 123.0 and robot["robot"][0] == -5.0
    human = split_human_observation(obs["human_2"])
    obs["human_2"][[0, 10, 16 + 7]] = [1.5, 2.5, 3.5]  # own px, robot px, human 1's px
    assert (human["self"][0], human["robot"][0], human["others"][1, 0]) == (1.5, 2.5, 3.5)
    batch = np.zeros((2, 5, 9 + 7 * 4))
    assert split_robot_observation(batch)["humans"].shape == (2, 5, 4, 7)
    for length in (8, 10, 9 + 7 + 3):
        with pytest.raises(ValueError, match="robot observation"):
            split_robot_observation(np.zeros(length))


def test_policy_input_size_does_not_depend_on_the_model_or_crowd_size():
    widths = set()
    for model in ("sfm", "hsfm", "hsfm_original"):
        for n in (1, 5, 12):
            env = socialzoo.parallel_env(human_model=model, n_humans=n)
            obs, _ = env.reset(seed=1)
            robot, human = split_robot_observation(obs["robot"]), split_human_observation(
                obs["human_0"])
            widths.add((robot["robot"].shape, robot["humans"].shape[1],
                        human["self"].shape, human["others"].shape[1:]))
    assert widths == {((9,), 7, (10,), (7,))}


def test_robot_alone_reaches_its_goal():
    env = socialzoo.parallel_env(n_humans=0)
    obs, infos = env.reset(seed=0)
    assert env.agents == ["robot"] and set(obs) == {"robot"} and set(infos) == {"robot"}
    assert obs["robot"].shape == (9,)
    assert split_robot_observation(obs["robot"])["humans"].shape == (0, 7)
    steps = 0
    while env.agents:
        obs, rewards, terminations, truncations, infos = env.step(
            {"robot": np.array([0.0, 1.0], np.float32)})
        steps += 1
        assert set(rewards) == {"robot"}
    # 14 m at 1 m/s; the goal counts as reached within the robot radius (0.3 m)
    assert steps == 55
    assert infos["robot"]["outcome"] == "success" and rewards["robot"] == 1.0
    assert terminations == {"robot": True} and truncations == {"robot": False}
    assert infos["robot"]["min_distance"] == np.inf
    assert infos["robot"]["socialzoo"]["success"] == 1.0


def test_episode_ends_for_every_agent_at_once():
    env = socialzoo.parallel_env(n_humans=3, time_limit=2.0)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        assert env.agents == env.possible_agents
        _, rewards, terminations, truncations, _ = env.step(
            {"robot": np.array([0.0, 0.0], np.float32)})
        steps += 1
        assert set(terminations) == set(truncations) == set(env.possible_agents)
        assert len(set(terminations.values())) == 1 and len(set(truncations.values())) == 1
        assert set(rewards) == set(env.possible_agents)
    assert all(truncations.values()) and not any(terminations.values())
    assert steps == 8


def test_config_object_and_keywords_agree():
    from socialzoo.envs import EnvConfig

    cfg = EnvConfig(scenario="pt", n_humans=2, human_model="sfm")
    a = SocialNavParallelEnv(cfg)
    b = socialzoo.parallel_env(scenario="pt", n_humans=2, human_model="sfm")
    assert a.config == b.config
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    np.testing.assert_array_equal(split_robot_observation(oa["robot"])["humans"],
                                  split_robot_observation(ob["robot"])["humans"])
    with pytest.raises(ValueError, match="either an EnvConfig or keyword"):
        SocialNavParallelEnv(cfg, n_humans=3)
    assert cfg.discount == pytest.approx(0.9 ** 0.25)
    assert cfg.substeps == 25 and cfg.max_steps == 200


def test_gym_and_parallel_infos_carry_the_same_keys():
    import gymnasium

    gym_env = gymnasium.make("socialzoo/SocialNav-v0", n_humans=0)
    gym_env.reset(seed=4)
    par = socialzoo.parallel_env(n_humans=0)
    par.reset(seed=4)
    while True:
        _, _, terminated, truncated, gym_info = gym_env.step(np.array([0.0, 1.0], np.float32))
        _, _, _, _, infos = par.step({"robot": np.array([0.0, 1.0], np.float32)})
        assert set(gym_info) == set(infos["robot"])
        if terminated or truncated:
            break
    assert gym_info["socialzoo"] == infos["robot"]["socialzoo"]
