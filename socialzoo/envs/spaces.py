"""Observation and action spaces, and the checks that turn bad actions into clear errors."""

from __future__ import annotations

import math
from typing import cast

import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.observations import human_observation_size, robot_observation_size
from socialzoo.envs.robot import N_HEADINGS, N_SPEEDS
from socialzoo.scenarios.base import RANDOM_V_MAX_RANGE

N_DISCRETE_ACTIONS = 1 + N_HEADINGS * N_SPEEDS


def _box(shape: tuple[int, ...], dtype: np.dtype) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape=shape, dtype=dtype)


def robot_observation_space(cfg: EnvConfig) -> spaces.Box:
    """The robot's flat observation ``[9 + 7(N + K)]``, K = ``cfg.n_obstacle_rows``
    (:mod:`socialzoo.envs.observations`)."""
    return _box(
        (robot_observation_size(cfg.n_humans, cfg.n_obstacle_rows),), np.dtype(cfg.obs_dtype)
    )


def human_observation_space(cfg: EnvConfig) -> spaces.Box:
    """A human's flat observation ``[16 + 7(N-1)]`` (:mod:`socialzoo.envs.observations`)."""
    return _box((human_observation_size(cfg.n_humans),), np.dtype(cfg.obs_dtype))


def robot_action_space(cfg: EnvConfig) -> spaces.Space:
    """Velocity box (holonomic), (v, omega) box (unicycle) or Discrete(81)."""
    if cfg.action_type == "discrete":
        return spaces.Discrete(N_DISCRETE_ACTIONS)
    v = cfg.robot_v_max
    if cfg.robot_kinematics == "unicycle":
        return spaces.Box(
            np.array([-v, -cfg.robot_omega_max], np.float32),
            np.array([v, cfg.robot_omega_max], np.float32),
            dtype=np.float32,
        )
    return spaces.Box(-v, v, shape=(2,), dtype=np.float32)


def human_action_space(cfg: EnvConfig) -> spaces.Box:
    """A human's intent: its preferred velocity (m/s), norm clipped to its v0 when applied."""
    limit = RANDOM_V_MAX_RANGE[1] if cfg.randomize_attributes else _human_v_max(cfg)
    return spaces.Box(-limit, limit, shape=(2,), dtype=np.float32)


def _human_v_max(cfg: EnvConfig) -> float:
    return float(cfg.scenario_params.get("human_v_max", 1.0))


def check_robot_action(cfg: EnvConfig, action: object) -> np.ndarray:
    """Validate one robot action; returns float64 [2] or an int64 scalar array."""
    if cfg.action_type == "discrete":
        value = np.asarray(action)
        if value.shape not in ((), (1,)) or not np.issubdtype(value.dtype, np.integer):
            raise ValueError(
                f"robot action must be an integer in [0, {N_DISCRETE_ACTIONS}), got {action!r}"
            )
        index = int(value.reshape(()))
        if not 0 <= index < N_DISCRETE_ACTIONS:
            raise ValueError(f"robot action {index} is out of range [0, {N_DISCRETE_ACTIONS})")
        return np.asarray(index, dtype=np.int64)
    return check_vector_action("robot", action)


def check_vector_action(agent: str, action: object) -> np.ndarray:
    """Validate a 2-vector action: shape (2,), real, finite. Returns float64 [2]."""
    # iscomplexobj takes any object (its dtype, else np.asarray's); the stubs want ArrayLike
    if np.iscomplexobj(cast(npt.ArrayLike, action)):
        raise ValueError(f"action of {agent!r} must be real, got complex {action!r}")
    try:
        value = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"action of {agent!r} must be a numeric array of shape (2,), got {action!r}"
        ) from None
    if value.shape != (2,):
        raise ValueError(f"action of {agent!r} must have shape (2,), got shape {value.shape}")
    x, y = value.tolist()  # Python floats: cheaper to test than numpy scalars
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"action of {agent!r} contains NaN or inf: {[x, y]}")
    return value
