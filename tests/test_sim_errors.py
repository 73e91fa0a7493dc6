"""Bad input to the simulator raises ValueError naming the bad value."""

from __future__ import annotations

import numpy as np
import pytest

from socialzoo.sim import rollout


def valid(n: int = 2) -> dict:
    return {"position": np.zeros((n, 2)) + np.arange(n)[:, None], "velocity": np.zeros((n, 2)),
            "goal": np.ones((n, 2)) * 5, "radius": np.full(n, 0.3), "v_max": np.ones(n)}


def test_unknown_model_lists_known_ones():
    with pytest.raises(ValueError, match=r"unknown motion model 'sfmx'.*'hsfm'"):
        rollout("sfmx", valid(), 1)


def test_unknown_parameter_is_named():
    with pytest.raises(ValueError, match="unknown parameter 'Z'"):
        rollout("sfm", valid(), 1, params={"Z": 1.0})


@pytest.mark.parametrize("params, match", [
    ({"obstacle_force": "median"}, "must be one of"),
    ({"tau": 0.0}, "'tau'.*> 0"),
    ({"A": -1.0}, "'A'.*>= 0"),
    ({"A": float("nan")}, "'A'.*finite"),
    ({"A": "big"}, "'A'.*number"),
])
def test_bad_parameter_values(params, match):
    with pytest.raises(ValueError, match=match):
        rollout("hsfm", valid(), 1, params=params)


@pytest.mark.parametrize("key, value, match", [
    ("position", np.zeros((2, 3)), "position"),
    ("velocity", np.zeros((3, 2)), "velocity"),
    ("radius", np.full(3, 0.3), "radius"),
    ("radius", np.array([0.3, -0.1]), "radius.*> 0"),
    ("v_max", np.array([1.0, -1.0]), "v_max.*>= 0"),
    ("goal", np.array([[0.0, np.nan], [1.0, 1.0]]), "goal.*NaN"),
    ("heading", np.zeros(5), "heading"),
])
def test_bad_init_arrays(key, value, match):
    init = valid()
    init[key] = value
    with pytest.raises(ValueError, match=match):
        rollout("sfm", init, 1)


def test_missing_and_unknown_init_keys():
    init = valid()
    del init["goal"]
    with pytest.raises(ValueError, match="missing.*goal"):
        rollout("sfm", init, 1)
    with pytest.raises(ValueError, match="unknown keys.*'mass'"):
        rollout("sfm", {**valid(), "mass": np.ones(2)}, 1)


@pytest.mark.parametrize("steps", [-1, 1.5, True])
def test_bad_steps(steps):
    with pytest.raises(ValueError, match="steps"):
        rollout("sfm", valid(), steps)


@pytest.mark.parametrize("dt", [0.0, -0.01, float("inf")])
def test_bad_dt(dt):
    with pytest.raises(ValueError, match="dt"):
        rollout("sfm", valid(), 1, dt=dt)


@pytest.mark.parametrize("obstacle, match", [
    ({"type": "blob"}, "unknown type 'blob'"),
    ({"type": "circle", "center": (0, 0), "radius": 0.0}, "radius must be > 0"),
    ({"type": "polygon", "vertices": [(0, 0), (0, 1), (1, 1), (1, 0)]}, "counter-clockwise"),
    ({"type": "polygon", "vertices": [(0, 0), (1, 1)]}, ">= 3"),
    ({"type": "segment", "a": (1, 1), "b": (1, 1)}, "coincide"),
    ({"center": (0, 0)}, "'type'"),
])
def test_bad_obstacles(obstacle, match):
    with pytest.raises(ValueError, match=match):
        rollout("sfm", valid(), 1, obstacles=[obstacle])


def test_zero_steps_returns_initial_state_and_inputs_are_not_modified():
    init = valid()
    before = {k: v.copy() for k, v in init.items()}
    out = rollout("hsfm", init, 0)
    assert out["position"].shape == (1, 2, 2)
    np.testing.assert_array_equal(out["position"][0], init["position"])
    rollout("hsfm", init, 10)
    for key in before:
        np.testing.assert_array_equal(init[key], before[key])
