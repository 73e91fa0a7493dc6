"""Behaviour of the force models over whole rollouts."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.sim import rollout

FORCE_MODELS = ["sfm", "hsfm", "hsfm_original"]


def circle_swap(n: int, radius: float = 7.0) -> dict:
    angles = 2 * np.pi * np.arange(n) / n
    ring = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return {"position": ring, "velocity": np.zeros((n, 2)), "goal": -ring,
            "radius": np.full(n, 0.3), "v_max": np.ones(n)}


@pytest.mark.parametrize("model", FORCE_MODELS)
def test_lone_agent_reaches_goal_at_about_v_max(model):
    init = {"position": [[0.0, 0.0]], "velocity": [[0.0, 0.0]], "goal": [[10.0, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout(model, init, 1300)
    distance = np.linalg.norm(out["position"][:, 0] - [10.0, 0.0], axis=1)
    arrival = np.argmax(distance < 0.3) * 0.01
    # 9.7 m to cover at 1 m/s plus the tau = 0.5 s acceleration lag
    assert 9.7 < arrival < 10.7
    speeds = np.linalg.norm(out["velocity"][:, 0], axis=1)
    assert speeds.max() <= 1.0 + 1e-12
    assert speeds[300:900].min() > 0.99  # cruising at v0
    before = int(arrival / 0.01)  # past the goal the desired force is off and it coasts
    assert np.abs(out["position"][:before, 0, 1]).max() < 1e-9  # straight line


@pytest.mark.parametrize("model", FORCE_MODELS)
def test_head_on_pair_passes_with_bounded_overlap(model):
    init = {"position": [[-4.0, 0.0], [4.0, 0.0]], "velocity": [[0.0, 0.0], [0.0, 0.0]],
            "goal": [[4.0, 0.0], [-4.0, 0.0]], "radius": [0.3, 0.3], "v_max": [1.0, 1.0]}
    out = rollout(model, init, 2000)
    gap = np.linalg.norm(out["position"][:, 0] - out["position"][:, 1], axis=1)
    assert gap.min() > 0.6 - 0.1  # at most 10 cm of overlap
    final = out["position"][-1]
    assert np.linalg.norm(final[0] - [4.0, 0.0]) < 0.5
    assert np.linalg.norm(final[1] - [-4.0, 0.0]) < 0.5


@pytest.mark.parametrize("model", FORCE_MODELS)
def test_agent_never_passes_through_a_wall(model):
    wall = [{"type": "segment", "a": (2.0, -5.0), "b": (2.0, 5.0)}]
    init = {"position": [[0.0, 0.0]], "velocity": [[1.0, 0.0]], "goal": [[6.0, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout(model, init, 1500, obstacles=wall)
    assert out["position"][:, 0, 0].max() < 2.0 - 0.2


@pytest.mark.parametrize("model", FORCE_MODELS)
def test_agent_walks_around_a_circular_obstacle(model):
    disc = [{"type": "circle", "center": (3.0, 0.05), "radius": 1.0}]
    init = {"position": [[0.0, 0.0]], "velocity": [[0.0, 0.0]], "goal": [[6.0, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout(model, init, 2500, obstacles=disc)
    clearance = np.linalg.norm(out["position"][:, 0] - [3.0, 0.05], axis=1) - 1.0
    assert clearance.min() > 0.0  # the centre never enters the disc
    if model != "hsfm_original":
        # the original HSFM faces its desired force, i.e. straight into the disc, and can
        # stall in front of it (the local minimum the study's total-force heading removes)
        assert np.linalg.norm(out["position"][-1, 0] - [6.0, 0.0]) < 0.5


@pytest.mark.parametrize("model", FORCE_MODELS)
def test_25_agents_swap_sides_without_nan(model):
    init = circle_swap(25)
    out = rollout(model, init, 3000)
    assert np.all(np.isfinite(out["position"])) and np.all(np.isfinite(out["velocity"]))
    assert np.all(np.linalg.norm(out["velocity"], axis=-1) <= 1.0 + 1e-12)
    final_error = np.linalg.norm(out["position"][-1] - init["goal"], axis=1)
    assert np.median(final_error) < 1.0


def test_modified_hsfm_keeps_agents_further_apart_than_original():
    # the study's Fig. 2: 5 agents crossing a circle; total-force heading avoids better
    init = circle_swap(5, radius=4.0)
    gaps = {}
    for model in ("hsfm", "hsfm_original"):
        pos = rollout(model, init, 1200)["position"]
        diff = pos[:, :, None] - pos[:, None, :]
        dist = np.linalg.norm(diff, axis=-1) + np.eye(5) * 1e9
        gaps[model] = dist.min()
    assert gaps["hsfm"] > gaps["hsfm_original"]


def test_sfm_heading_is_velocity_angle():
    init = {"position": [[0.0, 0.0]], "velocity": [[0.0, 0.5]], "goal": [[5.0, 0.0]],
            "radius": [0.3], "v_max": [1.0]}
    out = rollout("sfm", init, 50)
    vel = out["velocity"][:, 0]
    np.testing.assert_allclose(out["heading"][:, 0], np.arctan2(vel[:, 1], vel[:, 0]),
                               atol=1e-12)
    rate = np.diff(out["heading"][:, 0]) / 0.01
    np.testing.assert_allclose(out["angular_velocity"][1:, 0], rate, atol=1e-9)
