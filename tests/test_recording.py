"""The episode recorder: rows by hand, the first goals kept when the scenario moves them,
and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.envs.recording import EpisodeRecorder
from socialzoo.scenarios import make_scenario


def _layout(seed=0, n=2):
    return make_scenario("cc").sample(n, np.random.default_rng(seed))


def test_rows_by_hand_and_the_first_goals():
    layout = _layout()
    first_goal = layout.goal.copy()
    recorder = EpisodeRecorder(batch_size=2, n_humans=2, max_steps=3, dt=0.25)
    recorder.start(1, layout, robot_radius=0.3)
    robot_position = np.array([[9.0, 9.0], [0.5, -3.5]])
    robot_velocity = np.array([[9.0, 9.0], [0.0, 1.0]])
    human_position = np.arange(8.0).reshape(2, 2, 2)
    recorder.step(np.array([0, 1]), robot_position, robot_velocity, human_position,
                  reward=np.array([9.0, -0.1]), min_distance=np.array([9.0, 0.7]))
    layout.goal[:] = 42.0  # a scenario rule moves the goals in place
    record = recorder.finish(1, steps=1, outcome="timeout")
    np.testing.assert_array_equal(record.robot_position, [layout.robot_start, [0.5, -3.5]])
    np.testing.assert_array_equal(record.robot_velocity, [[0.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(record.human_position[1], human_position[1])
    np.testing.assert_array_equal(record.rewards, [-0.1])
    np.testing.assert_array_equal(record.min_step_distance, [0.7])
    np.testing.assert_array_equal(record.human_goal, first_goal)
    assert record.dt == 0.25 and record.robot_radius == 0.3 and record.outcome == "timeout"
    assert recorder.finished == [None, record]
    recorder.start(1, _layout(1), robot_radius=0.3)
    assert recorder.finished[1] is None  # a new episode runs in that slot


def test_fused_buffers_follow_the_episode():
    recorder = EpisodeRecorder(batch_size=1, n_humans=2, max_steps=4, dt=0.25, fused=True)
    assert recorder.buffers is None
    recorder.start(0, _layout(), robot_radius=0.3)
    buffers = recorder.buffers
    assert buffers is not None and buffers[2].shape == (5, 2, 2)
    for buffer, row in zip(buffers, ([1.0, 2.0], [0.5, 0.0], np.ones((2, 2)), 0.3, 1.5),
                           strict=True):
        buffer[0 if buffer.ndim == 1 else 1] = row  # what the core's kernel writes
    record = recorder.finish(0, steps=1, outcome="success")
    assert recorder.buffers is None
    np.testing.assert_array_equal(record.robot_position[1], [1.0, 2.0])
    assert record.rewards.tolist() == [0.3] and record.min_step_distance.tolist() == [1.5]


def test_errors():
    with pytest.raises(ValueError, match="batch_size 2"):
        EpisodeRecorder(batch_size=2, n_humans=1, max_steps=3, dt=0.25, fused=True)
    recorder = EpisodeRecorder(batch_size=2, n_humans=2, max_steps=3, dt=0.25)
    with pytest.raises(RuntimeError, match="episode 0 is not being recorded"):
        recorder.finish(0, steps=1, outcome="success")
