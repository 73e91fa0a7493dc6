"""Property tests (hypothesis) for every registered motion model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from socialzoo.sim import MODELS, rollout

SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def crowds(draw, max_agents: int = 8):
    n = draw(st.integers(1, max_agents))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return {
        "position": rng.uniform(-3.0, 3.0, (n, 2)),
        "velocity": rng.uniform(-0.5, 0.5, (n, 2)),
        "goal": rng.uniform(-6.0, 6.0, (n, 2)),
        "radius": rng.uniform(0.2, 0.5, n),
        "v_max": rng.uniform(0.5, 1.5, n),
        "heading": rng.uniform(-np.pi, np.pi, n),
    }


OBSTACLES = [{"type": "circle", "center": (0.0, 4.0), "radius": 0.7},
             {"type": "segment", "a": (-5.0, -4.0), "b": (5.0, -4.0)},
             {"type": "polygon", "vertices": [(4.0, -1.0), (5.0, -1.0), (5.0, 1.0), (4.0, 1.0)]}]


@SETTINGS
@given(init=crowds(), model=st.sampled_from(sorted(MODELS)), walls=st.booleans())
def test_finite_and_speed_limited(init, model, walls):
    out = rollout(model, init, 100, obstacles=OBSTACLES if walls else None)
    for key in ("position", "velocity", "heading", "angular_velocity"):
        assert np.all(np.isfinite(out[key])), key
    speed = np.linalg.norm(out["velocity"][1:], axis=-1)
    assert np.all(speed <= init["v_max"] * (1 + 1e-12))


@SETTINGS
@given(init=crowds(), model=st.sampled_from(sorted(MODELS)))
def test_same_input_gives_bit_identical_output(init, model):
    first = rollout(model, init, 60, obstacles=OBSTACLES)
    second = rollout(model, {k: v.copy() for k, v in init.items()}, 60, obstacles=OBSTACLES)
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), model=st.sampled_from(sorted(MODELS)))
def test_batched_crowds_equal_separate_rollouts(seed, model):
    rng = np.random.default_rng(seed)
    batch, n = 3, 4
    init = {
        "position": rng.uniform(-3, 3, (batch, n, 2)),
        "velocity": rng.uniform(-0.5, 0.5, (batch, n, 2)),
        "goal": rng.uniform(-6, 6, (batch, n, 2)),
        "radius": np.full((batch, n), 0.3),
        "v_max": np.ones((batch, n)),
    }
    together = rollout(model, init, 40)
    for b in range(batch):
        alone = rollout(model, {k: v[b] for k, v in init.items()}, 40)
        for key in alone:
            np.testing.assert_array_equal(together[key][:, b], alone[key])


@pytest.mark.slow
def test_threaded_batches_equal_serial_batches():
    from socialzoo.sim import set_sim_threads

    rng = np.random.default_rng(7)
    batch, n = 9, 4  # >= PARALLEL_MIN_CROWDS, not a multiple of the thread count
    init = {
        "position": rng.uniform(-3, 3, (batch, n, 2)),
        "velocity": rng.uniform(-0.5, 0.5, (batch, n, 2)),
        "goal": rng.uniform(-6, 6, (batch, n, 2)),
        "radius": np.full((batch, n), 0.3),
        "v_max": np.ones((batch, n)),
    }
    for model in sorted(MODELS):
        serial = rollout(model, init, 30)
        set_sim_threads(2)
        try:
            threaded = rollout(model, init, 30)
        finally:
            set_sim_threads(1)
        for key in serial:
            np.testing.assert_array_equal(threaded[key], serial[key])
    with pytest.raises(ValueError, match="threads"):
        set_sim_threads(0)
