"""Robot kinematics: turning an action into the velocity held over one robot step."""

from __future__ import annotations

import numpy as np

N_SPEEDS = 5
N_HEADINGS = 16


def discrete_action_set(v_max: float = 1.0) -> np.ndarray:
    """The reference's 81 holonomic actions as world-frame velocities [81, 2] (m/s).

    Index 0 is "stop"; then, heading-major, 16 headings 2 pi k / 16 (k = 0..15) times
    5 speeds (e^{(i+1)/5} - 1) / (e - 1) * v_max (i = 0..4): index 1 + 5 k + i.
    """
    speeds = (np.exp((np.arange(N_SPEEDS) + 1) / N_SPEEDS) - 1) / (np.e - 1) * v_max
    headings = np.linspace(0.0, 2 * np.pi, N_HEADINGS, endpoint=False)
    h, s = np.meshgrid(headings, speeds, indexing="ij")
    moves = np.stack([s * np.cos(h), s * np.sin(h)], axis=-1).reshape(-1, 2)
    return np.concatenate([np.zeros((1, 2)), moves])


def clip_norm(velocity: np.ndarray, v_max: float | np.ndarray) -> np.ndarray:
    """Scale rows of ``velocity`` [..., 2] whose norm exceeds ``v_max`` (a float, or an
    array broadcasting against [..., 1]) back onto it."""
    speed = np.linalg.norm(velocity, axis=-1, keepdims=True)
    scale = np.where(speed > v_max, v_max / np.maximum(speed, 1e-300), 1.0)
    return velocity * scale


def unicycle_velocity(
    heading: np.ndarray, action: np.ndarray, v_max: float, omega_max: float, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """CrowdNav-style unicycle step: turn first, then move straight for ``dt`` s.

    Args:
        heading: [B] current robot headings (rad).
        action: [B, 2] (v m/s, omega rad/s), clipped to |v| <= v_max, |omega| <= omega_max.
    Returns:
        (velocity [B, 2] held over the step, new heading [B]).
    """
    v = np.clip(action[:, 0], -v_max, v_max)
    omega = np.clip(action[:, 1], -omega_max, omega_max)
    new_heading = (heading + omega * dt + np.pi) % (2 * np.pi) - np.pi
    return np.stack([v * np.cos(new_heading), v * np.sin(new_heading)], axis=1), new_heading
