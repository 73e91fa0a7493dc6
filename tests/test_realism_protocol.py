"""The prediction protocol on synthetic recordings: replay exactness, baselines, replayed
neighbours, the everyone-simulated mode."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.realism.data import Recording
from socialzoo.realism.protocol import (
    OBS_FRAMES,
    PRED_FRAMES,
    WINDOW_FRAMES,
    initial_state,
    make_windows,
    predict,
    predictors,
)

T = 0.4 * np.arange(WINDOW_FRAMES)


def recording(tracks: dict[int, tuple[int, np.ndarray]]) -> Recording:
    """Recording from {id: (first grid frame, positions [n, 2])}."""
    n_frames = max(f + len(p) for f, p in tracks.values())
    ids = np.array(sorted(tracks))
    pos = np.full((n_frames, ids.size, 2), np.nan)
    for col, pid in enumerate(ids):
        first, track = tracks[pid]
        pos[first:first + len(track), col] = track
    return Recording("synthetic", 10 * np.arange(n_frames), ids, pos)


def straight(p0, v, n=WINDOW_FRAMES, t0=0.0):
    return np.asarray(p0, float) + np.outer(t0 + 0.4 * np.arange(n), v)


def ade(pred, windows):
    return float(np.linalg.norm(pred - windows.truth()[1], axis=-1).mean())


def test_replayed_agent_reproduces_its_track_exactly():
    curved = np.stack([np.cos(0.1 * np.arange(24)), np.sin(0.1 * np.arange(24))], -1) * 4.0
    rec = recording({1: (0, curved), 2: (2, straight((1.0, 1.0), (0.3, -0.2), 20)),
                     3: (5, straight((0.5, 3.0), (0.1, 0.0), 9))})
    for mode in ("replayed", "scene"):
        windows = make_windows(rec, mode)
        assert len(windows) > 0
        pred = predict("replay", windows)
        _, future = windows.truth()
        used = windows.agents >= 0
        np.testing.assert_array_equal(pred[used], future[used])  # ADE exactly 0
    # the check can fail: the tracks move, so one frame of offset in the timing would show
    obs, future = windows.truth()
    shifted = np.concatenate([obs[:, :, -1:], future[:, :, :-1]], axis=2)
    assert np.nanmin(np.linalg.norm(pred - shifted, axis=-1)) > 0.1


def test_constant_velocity_is_exact_on_a_straight_walker():
    rec = recording({1: (0, straight((2.0, -1.0), (1.1, 0.3), 26))})
    windows = make_windows(rec)
    assert len(windows) == 7
    assert ade(predict("constant_velocity", windows), windows) < 1e-12
    # a turning walker: constant velocity is wrong
    turning = straight((0.0, 0.0), (1.0, 0.0)) + np.outer(T ** 2, (0.0, 0.2))
    windows = make_windows(recording({1: (0, turning)}))
    assert ade(predict("constant_velocity", windows), windows) > 0.1


def test_straight_line_walks_to_the_goal_at_the_observed_speed():
    # observed at 0.5 m/s along x (last at 1.4 m), then the real track goes to (10, 0):
    # the baseline walks 0.2 m per frame towards it
    obs = straight((0.0, 0.0), (0.5, 0.0), OBS_FRAMES)
    future = np.stack([np.linspace(4.3, 10.0, PRED_FRAMES), np.zeros(PRED_FRAMES)], -1)
    windows = make_windows(recording({1: (0, np.concatenate([obs, future]))}))
    pred = predict("straight_line", windows)[0, 0]
    np.testing.assert_allclose(pred[:, 0], 1.4 + 0.2 * np.arange(1, 13))
    np.testing.assert_allclose(pred[:, 1], 0.0)
    # fast walker: stops at the goal
    obs = straight((0.0, 0.0), (3.0, 0.0), OBS_FRAMES)
    future = np.stack([np.full(PRED_FRAMES, 22.0), np.zeros(PRED_FRAMES)], -1)
    windows = make_windows(recording({1: (0, np.concatenate([obs, future]))}))
    pred = predict("straight_line", windows)[0, 0]
    np.testing.assert_allclose(pred[:, 0], np.minimum(8.4 + 1.2 * np.arange(1, 13), 22.0))


def test_initial_state_from_the_observed_frames():
    obs = straight((0.0, 0.0), (1.0, 0.0), OBS_FRAMES)
    obs[:-1] *= 0.5  # 0.5 m/s first, then 4 m/s over the last frame: 1 m/s on average
    track = np.concatenate([obs, straight(obs[-1] + (0.4, 0.0), (1.0, 0.0), PRED_FRAMES)])
    init = initial_state(make_windows(recording({1: (0, track)})))
    np.testing.assert_allclose(init["position"][0, 0], obs[-1])
    np.testing.assert_allclose(init["velocity"][0, 0], [4.0, 0.0])
    np.testing.assert_allclose(init["v0"][0, 0], 1.0)
    np.testing.assert_allclose(init["goal"][0, 0], track[-1])


@pytest.mark.parametrize("model", ["sfm", "hsfm", "orca"])
def test_models_react_to_replayed_neighbours_only_where_present(model):
    agent = straight((0.0, 0.0), (1.0, 0.0))
    blocker = np.tile([[6.0, 0.05]], (14, 1))  # stands on the agent's path, frames 6-19
    alone = make_windows(recording({1: (0, agent)}))
    free = predict(model, alone)
    assert ade(free, alone) < 0.05  # walks its straight line to its goal
    windows = make_windows(recording({1: (0, agent), 2: (6, blocker)}))
    assert ade(predict(model, windows), windows) > 0.1  # avoids the standing person
    # a neighbour far away (forces below 1e-70 N) or absent changes nothing
    far = make_windows(recording({1: (0, agent), 2: (6, blocker + 100.0)}))
    np.testing.assert_allclose(predict(model, far), free, rtol=0.0, atol=1e-12)
    gone = make_windows(recording({1: (0, agent), 2: (0, np.tile([[6.0, 0.05]], (6, 1)))}))
    np.testing.assert_allclose(predict(model, gone), free, rtol=0.0, atol=1e-12)
    # only the pool_slots nearest count: with one slot a second, farther person is unseen
    two = make_windows(recording({1: (0, agent), 2: (6, blocker),
                                  3: (6, np.tile([[10.0, -0.3]], (14, 1)))}))
    np.testing.assert_array_equal(predict(model, two, pool_slots=1),
                                  predict(model, windows, pool_slots=1))
    assert np.any(predict(model, two) != predict(model, windows))


def test_scene_mode_simulates_everyone_observed_throughout():
    a = straight((0.0, 0.0), (1.0, 0.0))
    b = straight((10.0, 0.1), (-1.0, 0.0))
    rec = recording({1: (0, a), 2: (0, b), 3: (3, straight((5.0, 5.0), (0.0, -0.5), 10))})
    windows = make_windows(rec, "scene")
    assert len(windows) == 1 and windows.agents.tolist() == [[0, 1]]
    pred = predict("sfm", windows)
    assert pred.shape == (1, 2, PRED_FRAMES, 2)
    # head-on walkers simulated together avoid each other: both leave their straight lines
    assert np.all(np.abs(pred[0, :, :, 1] - [[0.0], [0.1]]).max(axis=1) > 0.05)


def test_bad_arguments():
    windows = make_windows(recording({1: (0, straight((0.0, 0.0), (1.0, 0.0)))}))
    assert "constant_velocity" in predictors() and "sfm" in predictors()
    with pytest.raises(ValueError, match="unknown model 'nope'"):
        predict("nope", windows)
    with pytest.raises(ValueError, match="takes no parameters"):
        predict("constant_velocity", windows, {"tau": 1.0})
    with pytest.raises(ValueError, match="unknown parameter 'tauu'"):
        predict("sfm", windows, {"tauu": 1.0})
    with pytest.raises(ValueError, match="substep must divide"):
        predict("sfm", windows, substep=0.03)
    with pytest.raises(ValueError, match="pool_slots"):
        predict("sfm", windows, pool_slots=-1)
    with pytest.raises(ValueError, match="radius"):
        predict("sfm", windows, radius=0.0)
    with pytest.raises(ValueError, match="mode"):
        make_windows(windows.recording, "everyone")
