"""The tools researchers already use, on the environment as they would call them:
Gymnasium's episode statistics (single and vector), Stable-Baselines3 with and without
Monitor, torchrl's GymEnv and PettingZooWrapper state, SuperSuit's vector env for a
shared human policy; and the learner-facing options (observation frame, shaped reward)."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import socialzoo
from socialzoo.envs import EnvConfig
from socialzoo.envs.config import UnknownOptionError
from socialzoo.envs.frames import to_frame

ENV_ID = "socialzoo/SocialNav-v0"
SMALL = {"n_humans": 2, "time_limit": 3.0}  # 12 robot steps per episode


STAND = np.zeros(2, np.float32)


def _episode(env, action=STAND):
    """Steps ``env`` (reset with seed 0) until the episode ends; (infos, rewards)."""
    env.reset(seed=0)
    infos, rewards, done = [], [], False
    while not done:
        _, reward, terminated, truncated, info = env.step(action)
        infos.append(info)
        rewards.append(reward)
        done = terminated or truncated
    return infos, rewards


# -- 1. the study's metrics under our own key -------------------------------------------


def test_record_episode_statistics_keeps_the_study_metrics():
    env = gymnasium.wrappers.RecordEpisodeStatistics(gymnasium.make(ENV_ID, **SMALL))
    infos, rewards = _episode(env)  # standing still: a timeout after 12 steps
    last = infos[-1]
    assert last["episode"]["l"] == len(rewards) == 12
    assert last["episode"]["r"] == pytest.approx(sum(rewards))
    assert last["socialzoo"]["timeout"] == 1.0 and last["socialzoo"]["time_to_goal"] is None
    assert "episode" not in infos[0] and "socialzoo" not in infos[0]


def test_record_episode_statistics_rejects_an_info_episode_key():
    """The wrapper refuses an env that writes info["episode"] (what the env used to do)."""

    class Colliding(gymnasium.Wrapper):
        def step(self, action):
            out = self.env.step(action)
            out[4]["episode"] = {"success": 0.0}
            return out

    env = gymnasium.wrappers.RecordEpisodeStatistics(Colliding(gymnasium.make(ENV_ID, **SMALL)))
    with pytest.raises(AssertionError):  # at the episode's end, where it writes its own
        _episode(env)


def test_vector_record_episode_statistics():
    envs = gymnasium.wrappers.vector.RecordEpisodeStatistics(
        gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync", **SMALL))
    envs.reset(seed=0)
    for _ in range(12):
        _, _, terminated, truncated, infos = envs.step(np.zeros((2, 2), np.float32))
    assert (terminated | truncated).all()
    assert infos["episode"]["l"].tolist() == [12, 12]
    assert infos["socialzoo"]["timeout"].tolist() == [1.0, 1.0]


def test_sb3_ppo_with_and_without_monitor():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    check_env(gymnasium.make(ENV_ID, **SMALL).unwrapped, warn=False)
    # without Monitor: PPO only reads info["episode"] when a Monitor wrote it
    bare = DummyVecEnv([lambda: gymnasium.make(ENV_ID, **SMALL)])
    PPO("MlpPolicy", bare, n_steps=24, batch_size=24, n_epochs=1, seed=0).learn(48)
    # with Monitor: SB3's statistics and the study's metrics side by side
    monitored = Monitor(gymnasium.make(ENV_ID, **SMALL))
    infos, rewards = _episode(monitored)
    assert infos[-1]["episode"]["l"] == 12
    assert infos[-1]["episode"]["r"] == pytest.approx(sum(rewards), abs=1e-5)
    assert infos[-1]["socialzoo"]["timeout"] == 1.0
    model = PPO("MlpPolicy", DummyVecEnv([lambda: Monitor(gymnasium.make(ENV_ID, **SMALL))]),
                n_steps=24, batch_size=24, n_epochs=1, seed=0).learn(48)
    assert [ep["l"] for ep in model.ep_info_buffer] == [12] * 4


# -- 3. unknown options are a TypeError (and a ValueError) ------------------------------


def test_unknown_option_is_a_type_error_and_a_value_error():
    with pytest.raises(TypeError) as caught:
        EnvConfig.from_kwargs(n_humans=2, frameskip=1)
    assert isinstance(caught.value, ValueError) and isinstance(caught.value, UnknownOptionError)
    message = str(caught.value)
    assert message.startswith("unknown env option(s) ['frameskip']; valid options: [")
    assert "unexpected keyword argument 'frameskip'" in message  # Python's wording
    with pytest.raises(ValueError, match=r"unknown env option\(s\) \['bogus'\]"):
        socialzoo.parallel_env(bogus=1)
    with pytest.raises(TypeError, match="bogus"):
        gymnasium.make(ENV_ID, bogus=1)
    EnvConfig.from_kwargs(n_humans=2)  # known options pass


def test_torchrl_gym_env():
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(ENV_ID, **SMALL)
    check_env_specs(env, seed=0)
    rollout = env.rollout(20)  # past the end: torchrl resets on its own
    assert rollout["observation"].shape == (12, 9 + 7 * 2)
    assert rollout["next", "truncated"][-1].item()
    with pytest.raises(TypeError, match="bogus"):
        GymEnv(ENV_ID, bogus=1)


# -- 4. the state follows obs_dtype -------------------------------------------------------


@pytest.mark.parametrize("obs_dtype", ["float32", "float64"])
def test_torchrl_pettingzoo_wrapper_state(obs_dtype):
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    env = PettingZooWrapper(socialzoo.parallel_env(obs_dtype=obs_dtype, **SMALL),
                            return_state=True, use_mask=True)
    data = env.rollout(3)
    torch_dtype = getattr(torch, obs_dtype)
    assert data["state"].dtype == torch_dtype == env.observation_spec["state"].dtype
    assert data["state"].shape == (3, 9 + 10 * 2)
    assert data["robot", "observation"].dtype == torch_dtype


# -- the Gymnasium spec's step limit ------------------------------------------------------


def test_gymnasium_spec_max_episode_steps():
    assert gymnasium.spec(ENV_ID).max_episode_steps == EnvConfig().max_steps == 200
    env = gymnasium.make(ENV_ID, n_humans=0)
    assert isinstance(env, gymnasium.wrappers.TimeLimit) or env.spec.max_episode_steps == 200
    assert env.spec.max_episode_steps == 200
    # another limit: pass it to make (or -1 and let the env truncate itself)
    infos, _ = _episode(gymnasium.make(ENV_ID, n_humans=0, max_cycles=5, max_episode_steps=5))
    assert len(infos) == 5 and infos[-1]["outcome"] == "timeout"
    infos, _ = _episode(gymnasium.make(ENV_ID, n_humans=0, max_cycles=5, max_episode_steps=-1))
    assert len(infos) == 5


# -- 2. observation frames and the shaped reward ------------------------------------------


def test_goal_frame_by_hand():
    """Robot at (1, 1) heading +x, goal (1, 5): the goal frame's x axis is world +y."""
    robot = [1.0, 1.0, 0.5, 0.0, 1.0, 5.0, 0.3, 1.0, 0.0]  # px py vx vy gx gy r v_max heading
    human = [2.0, 1.0, 0.0, 1.0, 0.4, math.pi / 2, 0.2]    # px py vx vy r heading omega
    goal = to_frame(np.array(robot + human), "goal")
    np.testing.assert_allclose(goal[:9], [0, 0, 0, -0.5, 4, 0, 0.3, 1.0, -math.pi / 2],
                               atol=1e-12)
    np.testing.assert_allclose(goal[9:], [0, -1, 1, 0, 0.4, 0, 0.2], atol=1e-12)
    own = to_frame(np.array(robot + human), "robot")  # heading 0: only translated
    np.testing.assert_allclose(own[9:11], [1, 0], atol=1e-12)
    np.testing.assert_array_equal(to_frame(np.array(robot + human), "world"), robot + human)
    with pytest.raises(ValueError, match="observation_frame"):
        to_frame(np.array(robot), "body")
    with pytest.raises(ValueError, match="9 \\+ 7k"):
        to_frame(np.zeros(12), "goal")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-20, 20), min_size=9 + 14, max_size=9 + 14),
       st.sampled_from(["robot", "goal"]))
def test_frames_are_rigid(values, frame):
    """Distances, speeds and relative headings are those of the world frame."""
    world = np.array(values)
    world[6:8] = np.abs(world[6:8]) + 0.1
    out = to_frame(world, frame)
    parts = [(world[i:i + 2], out[i:i + 2]) for i in (0, 4, 9, 16)]  # robot, goal, humans
    for (w1, o1) in parts:
        for (w2, o2) in parts:
            assert np.linalg.norm(o1 - o2) == pytest.approx(np.linalg.norm(w1 - w2), abs=1e-9)
    for i in (2, 11, 18):  # velocities keep their speed
        assert np.linalg.norm(out[i:i + 2]) == pytest.approx(np.linalg.norm(world[i:i + 2]),
                                                             abs=1e-9)
    np.testing.assert_array_equal(out[[6, 7, 13, 15, 20, 22]], world[[6, 7, 13, 15, 20, 22]])
    assert np.allclose(out[0:2], 0.0)


def test_observation_frame_option_in_both_views():
    world = socialzoo.parallel_env(**SMALL)
    goal = socialzoo.parallel_env(observation_frame="goal", **SMALL)
    gym_goal = gymnasium.make(ENV_ID, observation_frame="goal", **SMALL)
    (ow, _), (og, _) = world.reset(seed=4), goal.reset(seed=4)
    gym_obs, _ = gym_goal.reset(seed=4)
    expected = to_frame(ow["robot"].astype(np.float64), "goal", np.float32)
    np.testing.assert_allclose(og["robot"], expected, atol=1e-5)
    np.testing.assert_array_equal(gym_obs, og["robot"])
    assert og["robot"].dtype == np.float32 and og["robot"][5] == pytest.approx(0.0, abs=1e-5)
    np.testing.assert_array_equal(og["human_0"], ow["human_0"])  # humans keep the world frame
    assert not np.allclose(og["robot"], ow["robot"])


def test_progress_reward_adds_the_progress_and_leaves_the_study_metrics():
    plain = socialzoo.parallel_env(**SMALL)
    shaped = socialzoo.parallel_env(progress_reward=2.0, **SMALL)
    plain.reset(seed=1)
    shaped.reset(seed=1)
    core = plain.unwrapped.core
    while plain.agents:
        before = np.linalg.norm(core.robot_goal[0] - core.robot.position[0])
        action = {"robot": np.array([0.6, 0.3])}
        _, r_plain, _, _, i_plain = plain.step(action)
        _, r_shaped, _, _, i_shaped = shaped.step(action)
        after = np.linalg.norm(core.robot_goal[0] - core.robot.position[0])
        assert r_shaped["robot"] == pytest.approx(r_plain["robot"] + 2.0 * (before - after),
                                                  abs=1e-12)
        assert i_shaped["robot"]["discounted_return"] == i_plain["robot"]["discounted_return"]
    assert i_shaped["robot"]["socialzoo"] == i_plain["robot"]["socialzoo"]
    assert EnvConfig().progress_reward == 0.0 and EnvConfig().observation_frame == "world"
    with pytest.raises(ValueError, match="progress_reward"):
        EnvConfig(progress_reward=math.nan)
    with pytest.raises(ValueError, match="observation_frame"):
        EnvConfig(observation_frame="body")


# -- 6. SuperSuit + SB3: one shared policy for the humans ---------------------------------


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_supersuit_sb3_humans_only_shared_policy():
    ss = pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    env = socialzoo.parallel_env(robot=False, n_humans=3, time_limit=3.0,
                                 randomize_attributes=True)
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 1, num_cpus=0,
                                base_class="stable_baselines3")
    assert vec.num_envs == 3  # one slot per human, one policy for all
    PPO("MlpPolicy", vec, n_steps=12, batch_size=36, n_epochs=1).learn(36)  # no Monitor
    model = PPO("MlpPolicy", VecMonitor(vec), n_steps=12, batch_size=36, n_epochs=1).learn(72)
    assert [ep["l"] for ep in model.ep_info_buffer] == [12] * 6
    # the shared policy drives the humans of a robot env (same human observation layout)
    robot_env = socialzoo.parallel_env(n_humans=3, time_limit=3.0)
    obs, _ = robot_env.reset(seed=0)
    actions = {h: model.predict(obs[h], deterministic=True)[0]
               for h in robot_env.config.human_names}
    robot_env.step({"robot": np.zeros(2), **actions})
