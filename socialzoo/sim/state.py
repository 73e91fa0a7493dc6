"""Agent-state arrays of B independent crowds of N agents, and the robot seen by them.

Every array is float64 (bool for masks) with a leading batch dimension B, so one call
of a model kernel steps many crowds at once; a single crowd is simply B = 1.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numba as nb
import numpy as np
import numpy.typing as npt

from socialzoo.sim.libm import atan2

REQUIRED_INIT_KEYS = ("position", "velocity", "goal", "radius", "v_max")
OPTIONAL_INIT_KEYS = ("heading", "angular_velocity")


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles (rad) into [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def _as_float_array(name: str, value: object) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)  # always a private copy
    except (TypeError, ValueError) as exc:
        raise ValueError(f"init[{name!r}] is not numeric: {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"init[{name!r}] contains NaN or inf")
    return arr


@nb.njit(cache=True)
def _stop_agents(mask, velocity, body_velocity, angular_velocity):
    """Zero the velocities [N, 2], body velocities [N, 2] and angular velocities [N] of
    the agents in ``mask`` [N] (in place)."""
    for i in range(mask.shape[0]):
        if mask[i]:
            velocity[i, 0] = 0.0
            velocity[i, 1] = 0.0
            body_velocity[i, 0] = 0.0
            body_velocity[i, 1] = 0.0
            angular_velocity[i] = 0.0


@dataclass
class CrowdState:
    """State of B crowds of N agents (SI units).

    Attributes:
        position: [B, N, 2] m.
        velocity: [B, N, 2] m/s, world frame.
        heading: [B, N] rad (HSFM state; the velocity angle for the other models).
        angular_velocity: [B, N] rad/s.
        body_velocity: [B, N, 2] m/s, (forward, orthogonal) in the body frame (HSFM state).
        goal: [B, N, 2] m, each agent's current goal.
        radius: [B, N] m.
        v_max: [B, N] m/s, preferred = maximum speed v0.
    """

    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    angular_velocity: np.ndarray
    body_velocity: np.ndarray
    goal: np.ndarray
    radius: np.ndarray
    v_max: np.ndarray

    @property
    def batch_size(self) -> int:
        return int(self.position.shape[0])

    @property
    def n_agents(self) -> int:
        return int(self.position.shape[1])

    def copy(self) -> CrowdState:
        return CrowdState(**{k: v.copy() for k, v in self.__dict__.items()})

    def slot(self, b: int) -> CrowdState:
        """Crowd ``b`` alone (B = 1), as views of this state's arrays."""
        return CrowdState(**{k: v[b : b + 1] for k, v in self.__dict__.items()})

    def reset_agents(self, crowd: int, mask: np.ndarray) -> None:
        """Teleported agents of one crowd (bool mask [N]) restart at rest, facing their goal."""
        mask = np.asarray(mask, dtype=np.bool_)
        to_goal = self.goal[crowd] - self.position[crowd]
        np.copyto(self.heading[crowd], atan2(to_goal[:, 1], to_goal[:, 0]), where=mask)
        _stop_agents(
            mask, self.velocity[crowd], self.body_velocity[crowd], self.angular_velocity[crowd]
        )

    @classmethod
    def from_init(cls, init: Mapping[str, npt.ArrayLike]) -> CrowdState:
        """Build a validated state from an ``init`` mapping.

        ``init`` holds "position" [N,2] or [B,N,2], "velocity", "goal" (same shape),
        "radius" [N] or [B,N], "v_max", and optionally "heading" and "angular_velocity"
        (default: heading toward the goal, or 0 when at the goal; omega = 0).

        Raises:
            ValueError: naming the missing/unknown key, the wrong shape, NaN/inf,
                or a non-positive radius / negative v_max.
        """
        if not isinstance(init, Mapping):
            raise ValueError(f"init must be a mapping of arrays, got {type(init).__name__}")
        missing = [k for k in REQUIRED_INIT_KEYS if k not in init]
        if missing:
            raise ValueError(f"init is missing {missing}; required keys are {REQUIRED_INIT_KEYS}")
        unknown = sorted(set(init) - set(REQUIRED_INIT_KEYS) - set(OPTIONAL_INIT_KEYS))
        if unknown:
            raise ValueError(
                f"init has unknown keys {unknown}; allowed: "
                f"{REQUIRED_INIT_KEYS + OPTIONAL_INIT_KEYS}"
            )
        arrays = {k: _as_float_array(k, init[k]) for k in init}
        position = arrays["position"]
        if position.ndim == 2:
            arrays = {k: v[None] for k, v in arrays.items()}
            position = arrays["position"]
        if position.ndim != 3 or position.shape[2] != 2:
            raise ValueError(
                f"init['position'] must have shape [N, 2] or [B, N, 2], got {position.shape}"
            )
        bn = position.shape[:2]
        for key in ("velocity", "goal"):
            if arrays[key].shape != position.shape:
                raise ValueError(
                    f"init[{key!r}] has shape {np.shape(init[key])}, expected the shape "
                    f"of 'position' {np.shape(init['position'])}"
                )
        for key in ("radius", "v_max", "heading", "angular_velocity"):
            if key in arrays and arrays[key].shape != bn:
                raise ValueError(
                    f"init[{key!r}] has shape {np.shape(init[key])}, expected one value per "
                    f"agent {np.shape(init['position'])[:-1]}"
                )
        if np.any(arrays["radius"] <= 0.0):
            raise ValueError(f"init['radius'] must be > 0, got min {arrays['radius'].min()!r}")
        if np.any(arrays["v_max"] < 0.0):
            raise ValueError(f"init['v_max'] must be >= 0, got min {arrays['v_max'].min()!r}")
        if "heading" in arrays:
            heading = arrays["heading"]
        else:
            to_goal = arrays["goal"] - position
            heading = atan2(to_goal[..., 1], to_goal[..., 0])
        omega = arrays.get("angular_velocity", np.zeros(bn))
        velocity = arrays["velocity"]
        return cls(
            position=position,
            velocity=velocity,
            heading=heading,
            angular_velocity=omega,
            body_velocity=world_to_body(velocity, heading),
            goal=arrays["goal"],
            radius=arrays["radius"],
            v_max=arrays["v_max"],
        )


def world_to_body(velocity: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Rotate world-frame velocities [..., 2] into the body frame R(theta)^T v."""
    c, s = np.cos(heading), np.sin(heading)
    vx, vy = velocity[..., 0], velocity[..., 1]
    return np.stack([c * vx + s * vy, -s * vx + c * vy], axis=-1)


@dataclass
class Drive:
    """Externally chosen preferred velocities (the humans' "intent").

    Attributes:
        pref_velocity: [B, N, 2] m/s, held constant over the substeps of one call.
        given: [B, N] bool; where False the model computes its own goal-directed
            preferred velocity (the scripted behaviour).
    """

    pref_velocity: np.ndarray
    given: np.ndarray

    @classmethod
    def scripted(cls, batch_size: int, n_agents: int) -> Drive:
        return cls(np.zeros((batch_size, n_agents, 2)), np.zeros((batch_size, n_agents), bool))

    def slot(self, b: int) -> Drive:
        """Crowd ``b``'s drive alone (B = 1), as views."""
        return Drive(self.pref_velocity[b : b + 1], self.given[b : b + 1])


@dataclass
class RobotState:
    """The robot as seen by a crowd: a disc moving at a velocity held over the substeps.

    The crowd kernels move it (position += velocity * dt every substep) and, where
    ``visible``, let it repel/constrain the humans; humans never push the robot.

    Attributes:
        position: [B, 2] m.  velocity: [B, 2] m/s.  radius: [B] m.  visible: [B] bool
        (not given or None: every crowd sees the robot).
    """

    position: np.ndarray
    velocity: np.ndarray
    radius: np.ndarray
    visible: np.ndarray

    # written out (the dataclass keeps it) so that the argument may be None while the
    # attribute is always an array
    def __init__(
        self,
        position: np.ndarray,
        velocity: np.ndarray,
        radius: np.ndarray,
        visible: np.ndarray | None = None,
    ) -> None:
        self.position = position
        self.velocity = velocity
        self.radius = radius
        self.visible = np.ones(position.shape[0], dtype=np.bool_) if visible is None else visible

    def slot(self, b: int) -> RobotState:
        """Crowd ``b``'s robot alone (B = 1), as views."""
        return RobotState(
            self.position[b : b + 1],
            self.velocity[b : b + 1],
            self.radius[b : b + 1],
            self.visible[b : b + 1],
        )

    def copy(self) -> RobotState:
        return RobotState(
            self.position.copy(), self.velocity.copy(), self.radius.copy(), self.visible.copy()
        )

    @classmethod
    def absent(cls, batch_size: int) -> RobotState:
        """A placeholder robot that is never seen (for crowds without a robot)."""
        return cls(
            np.zeros((batch_size, 2)),
            np.zeros((batch_size, 2)),
            np.zeros(batch_size),
            np.zeros(batch_size, dtype=np.bool_),
        )


@dataclass
class Recorder:
    """Per-substep buffers filled by a model kernel ([n_substeps, B, N, ...])."""

    position: np.ndarray
    velocity: np.ndarray
    heading: np.ndarray
    angular_velocity: np.ndarray

    @classmethod
    def empty(cls) -> Recorder:
        """A zero-length recorder: the kernels skip recording."""
        return cls(
            np.empty((0, 0, 0, 2)), np.empty((0, 0, 0, 2)), np.empty((0, 0, 0)), np.empty((0, 0, 0))
        )

    @classmethod
    def allocate(cls, n_substeps: int, batch_size: int, n_agents: int) -> Recorder:
        shape = (n_substeps, batch_size, n_agents)
        return cls(np.empty(shape + (2,)), np.empty(shape + (2,)), np.empty(shape), np.empty(shape))

    @property
    def active(self) -> bool:
        return self.position.shape[0] > 0
