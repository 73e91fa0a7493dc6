"""Observation noise: Gaussian on the humans' positions and velocities relative to the
robot, sigma a fraction of the relative magnitude; the crowd itself is untouched."""

from __future__ import annotations

import numpy as np
import pytest

import socialzoo
from socialzoo.envs import split_human_observation, split_robot_observation
from socialzoo.envs.noise import noisy_relative


def _collect(sigma: float, episodes: int = 40, steps: int = 6):
    """Normalised observation errors (obs - truth) / |truth - robot| of every human."""
    env = socialzoo.parallel_env(scenario="cc", human_model="sfm", n_humans=5, noise=sigma,
                                 obs_dtype="float64")
    z_pos, z_vel, raw = [], [], []
    for seed in range(episodes):
        env.reset(seed=seed)
        for _ in range(steps):
            obs, *_ = env.step({"robot": np.array([0.5, 0.5])})
            core = env.core
            p, v = core.state.position[0], core.state.velocity[0]
            rel_p = p - core.robot.position[0]
            rel_v = v - core.robot.velocity[0]
            seen = split_robot_observation(obs["robot"])["humans"]
            z_pos.append((seen[:, :2] - p) / np.linalg.norm(rel_p, axis=1, keepdims=True))
            z_vel.append((seen[:, 2:4] - v) / np.linalg.norm(rel_v, axis=1, keepdims=True))
            raw.append(np.c_[np.linalg.norm(rel_p, axis=1), np.abs(seen[:, :2] - p)])
            if not env.agents:
                break
    return np.concatenate(z_pos), np.concatenate(z_vel), np.concatenate(raw)


@pytest.mark.parametrize("sigma", [0.1, 0.3])
def test_noise_std_is_sigma_times_the_relative_magnitude(sigma):
    z_pos, z_vel, raw = _collect(sigma)
    assert len(z_pos) >= 1000
    # the std of a std estimate from n normal samples is about sigma / sqrt(2 n): 5 of those
    tol = 5 * sigma / np.sqrt(2 * len(z_pos))
    for z in (z_pos, z_vel):
        np.testing.assert_allclose(z.std(axis=0), [sigma, sigma], atol=tol)
        np.testing.assert_allclose(z.mean(axis=0), [0.0, 0.0], atol=5 * sigma / np.sqrt(len(z)))
        assert abs(np.corrcoef(z[:, 0], z[:, 1])[0, 1]) < 0.1  # independent per coordinate
    # unnormalised: far humans are seen worse than near ones
    near, far = raw[raw[:, 0] < np.median(raw[:, 0])], raw[raw[:, 0] >= np.median(raw[:, 0])]
    assert far[:, 1:].mean() > 1.3 * near[:, 1:].mean()


def test_noise_leaves_the_other_features_and_the_humans_views_exact():
    env = socialzoo.parallel_env(n_humans=4, noise=0.3, obs_dtype="float64")
    env.reset(seed=1)
    for _ in range(4):
        obs, *_ = env.step({"robot": np.array([0.0, 0.6])})
    core, s = env.core, env.core.state
    robot_obs = split_robot_observation(obs["robot"])
    seen = robot_obs["humans"]
    assert np.all(seen[:, :4] != np.c_[s.position[0], s.velocity[0]])
    np.testing.assert_array_equal(seen[:, 4], s.radius[0])
    np.testing.assert_array_equal(seen[:, 5], s.heading[0])
    np.testing.assert_array_equal(seen[:, 6], s.angular_velocity[0])
    np.testing.assert_array_equal(robot_obs["robot"][:2], core.robot.position[0])
    for i in range(4):
        human_obs = split_human_observation(obs[f"human_{i}"])
        np.testing.assert_array_equal(human_obs["self"][:2], s.position[0, i])
        others = np.delete(np.arange(4), i)
        np.testing.assert_array_equal(human_obs["others"][:, :2], s.position[0, others])
    state = env.state()  # the global state is noise-free
    np.testing.assert_array_equal(state[9:].reshape(4, 10)[:, :2], s.position[0])


def test_zero_noise_is_exact():
    z_pos, z_vel, _ = _collect(0.0, episodes=3, steps=3)
    assert np.all(z_pos == 0.0) and np.all(z_vel == 0.0)


def _trajectory(noise: float, seed: int = 9, steps: int = 24):
    env = socialzoo.parallel_env(scenario="cc", human_model="hsfm", n_humans=5, noise=noise,
                                 obs_dtype="float64")
    obs, _ = env.reset(seed=seed)
    crowd = [env.core.state.position[0].copy()]
    seen, rewards = [split_robot_observation(obs["robot"])["humans"]], []
    for _ in range(steps):
        obs, rew, *_ = env.step({"robot": np.array([0.0, 0.7])})
        crowd.append(env.core.state.position[0].copy())
        seen.append(split_robot_observation(obs["robot"])["humans"])
        rewards.append(rew["robot"])
        if not env.agents:
            break
    return np.array(crowd), np.array(seen), np.array(rewards)


def test_noise_does_not_change_the_crowd():
    clean = _trajectory(0.0)
    noisy = _trajectory(0.3)
    assert len(clean[0]) == len(noisy[0]) > 20
    np.testing.assert_array_equal(clean[0], noisy[0])  # same humans, same motion
    np.testing.assert_array_equal(clean[2], noisy[2])  # the reward uses the truth
    assert np.abs(clean[1][:, :, :2] - noisy[1][:, :, :2]).max() > 0.1
    again = _trajectory(0.3)
    np.testing.assert_array_equal(noisy[1], again[1])  # noise is reproducible per seed
    other = _trajectory(0.3, seed=10)
    assert not np.array_equal(noisy[0][0], other[0][0])


def test_noisy_relative_helper():
    rngs = [np.random.default_rng(0), np.random.default_rng(1)]
    robot_p = np.array([[0.0, 0.0], [1.0, 1.0]])
    robot_v = np.zeros((2, 2))
    position = np.array([[[3.0, 4.0]], [[1.0, 1.0]]])  # 5 m away; on top of the robot
    velocity = np.array([[[0.0, 0.0]], [[1.0, 0.0]]])
    p, v = noisy_relative(rngs, robot_p, robot_v, position, velocity, 0.2)
    assert p.shape == v.shape == (2, 1, 2)
    np.testing.assert_array_equal(p[1], position[1])  # zero relative position: no noise
    np.testing.assert_array_equal(v[0], velocity[0])  # zero relative velocity: no noise
    eps = np.random.default_rng(0).standard_normal((2, 1, 2))
    np.testing.assert_allclose(p[0], position[0] + 0.2 * 5.0 * eps[0])


def test_the_lookahead_observes_its_prediction_with_the_same_noise():
    """Under measurement noise a value policy's look-ahead sees the predicted crowd as it
    sees the crowd (noisy), from its own streams: the env's observations are unchanged."""
    from socialzoo.policies.lookahead import HumanPredictor

    def run(sigma, predict):
        env = socialzoo.parallel_env(scenario="cc", human_model="hsfm", n_humans=5,
                                     noise=sigma, obs_dtype="float64")
        obs, _ = env.reset(seed=3)
        predictor = HumanPredictor(env.core.config, "model")
        seen, predicted, true = [], [], []
        for _ in range(5):
            if predict:
                position, _ = predictor.from_core(env.core)
                truth, _ = env.core.predict_humans(predictor.model, env.core.config.substeps,
                                                   env.core.config.human_dt)
                predicted.append(position[0])
                true.append(truth[0])
            obs, *_ = env.step({"robot": np.array([0.3, 0.2])})
            seen.append(split_robot_observation(obs["robot"])["humans"][:, :4])
        return np.array(seen), np.array(predicted), np.array(true)

    seen_alone, _, _ = run(0.2, predict=False)
    seen, predicted, true = run(0.2, predict=True)
    np.testing.assert_array_equal(seen, seen_alone)  # the env's noise is its own
    error = np.abs(predicted - true)
    assert error.max() > 0.05  # the true crowd is not handed to the value network
    again = run(0.2, predict=True)[1]
    np.testing.assert_array_equal(predicted, again)  # reproducible per seed
    _, clean, clean_true = run(0.0, predict=True)
    np.testing.assert_array_equal(clean, clean_true)  # no noise: the model's prediction
