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


def test_a_diverged_window_is_counted_and_left_out_not_averaged_as_nan():
    from socialzoo.realism.scores import summarize

    good = {"ade": np.array([0.2, 0.4]), "fde": np.array([0.3, 0.5]),
            "speed": np.full(24, 1.0), "speed_real": np.full(24, 1.0),
            "min_dist": np.array([1.0, 2.0]), "min_dist_real": np.array([1.0, 2.0]),
            "diverged": np.array([0])}
    bad = {k: v[:0] for k, v in good.items() if k != "diverged"} | {"diverged": np.array([1])}
    figures = summarize([good, bad])
    assert figures["windows"] == 3 and figures["diverged"] == 1
    assert figures["ade"] == pytest.approx(0.3) and figures["fde"] == pytest.approx(0.4)
    with pytest.raises(ValueError, match="1 diverged"):
        summarize([bad])



def test_window_samples_count_a_non_finite_prediction_as_diverged():
    n = WINDOW_FRAMES
    pos = np.full((n, 2, 2), np.nan)
    pos[:, 0] = np.outer(0.4 * np.arange(n), (1.0, 0.0))
    pos[:, 1] = np.outer(0.4 * np.arange(n), (0.0, 1.0)) + (9.0, 0.0)
    windows = make_windows(Recording("r", 10 * np.arange(n), np.arange(2), pos))
    fut = windows.truth()[1]
    pred = fut.copy()
    pred[0, 0, 3:] = np.nan  # the first agent's prediction blows up after frame 3
    samples = window_samples(windows, pred)
    assert samples["diverged"].tolist() == [1]
    assert samples["ade"].tolist() == [0.0] and samples["min_dist"].shape == (1,)
    assert samples["speed"].shape == (12,)
    figures = summarize([samples])
    assert figures["windows"] == 2 and figures["diverged"] == 1 and figures["ade"] == 0.0
    assert summarize([window_samples(windows, fut)])["diverged"] == 0
