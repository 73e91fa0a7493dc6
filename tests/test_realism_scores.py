"""Scores: ADE / FDE, speeds, minimum distances and collisions, hand-computed."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.realism.data import Recording
from socialzoo.realism.protocol import WINDOW_FRAMES, make_windows
from socialzoo.realism.scores import (
    displacement_errors,
    frame_speeds,
    overall,
    summarize,
    wasserstein_1d,
    window_samples,
)


def test_displacement_errors_by_hand():
    future = np.zeros((2, 1, 12, 2))
    pred = future.copy()
    pred[0, 0, :, 0] = 3.0  # 3 m off on every frame
    pred[1, 0, -1] = (3.0, 4.0)  # 5 m off on the last frame only
    ade, fde = displacement_errors(pred, future)
    np.testing.assert_allclose(ade, [3.0, 5.0 / 12])
    np.testing.assert_allclose(fde, [3.0, 5.0])
    future[1, 0] = np.nan  # unused slots are skipped
    ade, fde = displacement_errors(pred, future)
    np.testing.assert_allclose(ade, [3.0])


def test_speeds_and_wasserstein():
    track = np.array([[[0.4, 0.0], [0.8, 0.3]]])
    np.testing.assert_allclose(frame_speeds(np.zeros((1, 2)), track, 0.4), [[1.0, 1.25]])
    assert wasserstein_1d(np.array([0.0, 1.0]), np.array([1.0, 0.0])) == 0.0
    assert wasserstein_1d(np.array([0.0, 1.0]), np.array([0.5, 2.0])) == pytest.approx(0.75)
    with pytest.raises(ValueError, match="equal sizes"):
        wasserstein_1d(np.zeros(2), np.zeros(3))


def test_min_distance_and_collisions_against_the_recorded_neighbours():
    n = WINDOW_FRAMES
    pos = np.full((n, 3, 2), np.nan)
    pos[:, 0] = np.outer(0.4 * np.arange(n), (1.0, 0.0))  # the agent
    pos[1:, 1] = (5.0, 1.0)  # stands 1 m beside the path, x = 4.8 and 5.2 on frames 12, 13
    pos[3:6, 2] = (4.4, 0.1)  # near the path, but only on observed frames: ignored
    rec = Recording("r", 10 * np.arange(n), np.arange(3), pos)
    windows = make_windows(rec)
    assert windows.agents[:, 0].tolist() == [0]
    fut = windows.truth()[1]
    samples = window_samples(windows, fut)  # a perfect prediction
    np.testing.assert_allclose(samples["min_dist"], [np.hypot(0.2, 1.0)])
    np.testing.assert_allclose(samples["min_dist_real"], samples["min_dist"])
    np.testing.assert_allclose(samples["ade"], [0.0])
    np.testing.assert_allclose(samples["speed"], 1.0)
    moved = fut.copy()
    moved[0, 0, 5] = (5.0, 0.5)  # one frame 0.5 m from the standing person: a collision
    figures = summarize([window_samples(windows, moved)])
    assert figures["collision_rate"] == 1.0 and figures["collision_rate_real"] == 0.0
    assert figures["min_dist_median"] == pytest.approx(0.5)
    assert figures["windows"] == 1 and sum(figures["speed_hist"]) == 12
    with pytest.raises(ValueError, match="expected"):
        window_samples(windows, moved[:, :, :5])


def test_overall_averages_the_test_scenes_only():
    a = {"windows": 2, "ade": 1.0, "speed_hist": [1, 0]}
    b = {"windows": 3, "ade": 3.0, "speed_hist": [0, 2]}
    out = overall({"eth": a, "zara1": b, "zara3": {"windows": 9, "ade": 99.0,
                                                   "speed_hist": [5, 5]}})
    assert out == {"windows": 5, "ade": 2.0, "speed_hist": [1, 2]}
    with pytest.raises(ValueError, match="no test scene"):
        overall({"zara3": a})
