"""Measurement noise on the humans as the robot observes them (the study's noise test).

The humans' positions and velocities *relative to the robot* get zero-mean Gaussian
noise whose standard deviation is ``sigma`` times the relative vector's norm (isotropic,
per component): a human 4 m away with sigma = 0.1 is seen with 0.4 m of noise on each
coordinate. Each episode draws from its own random stream, so noise is reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def noisy_relative(
    rngs: Sequence[np.random.Generator],
    robot_position: np.ndarray,
    robot_velocity: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    sigma: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Noisy world-frame human positions/velocities [B, N, 2] (m, m/s) seen by the robot.

    Args:
        rngs: one generator per episode (B).
        robot_position, robot_velocity: [B, 2].
        position, velocity: [B, N, 2] true human states.
        sigma: noise level as a fraction of the relative magnitude (>= 0).
    """
    rel_p = position - robot_position[:, None]
    rel_v = velocity - robot_velocity[:, None]
    n = position.shape[1]
    eps = np.stack([rng.standard_normal((2, n, 2)) for rng in rngs])  # [B, 2, N, 2]
    scale_p = sigma * np.linalg.norm(rel_p, axis=-1, keepdims=True)
    scale_v = sigma * np.linalg.norm(rel_v, axis=-1, keepdims=True)
    return position + scale_p * eps[:, 0], velocity + scale_v * eps[:, 1]
