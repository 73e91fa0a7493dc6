"""PT, parallel traffic: a crowd flows in -x along a lane, the robot walks against it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from socialzoo.scenarios.base import Layout, Placer, Scenario, register_scenario
from socialzoo.scenarios.kernels import respawn_lane

_NO_VELOCITY = np.zeros((0, 2))  # respawn_lane's velocity when the caller passes none


@register_scenario("pt")
@dataclass(frozen=True)
class ParallelTraffic(Scenario):
    """Parallel traffic (spec "Scenarios: PT").

    Lane ``lane_length`` x ``lane_height`` centred at 0. Robot (-L/2 + 1, 0) -> (L/2 - 1, 0),
    i.e. (-6, 0) -> (6, 0). Humans: x ~ U[-L/2 + r, L/2 - r], y ~ U[-H/2, H/2], at least
    ``min_gap`` edge to edge from each other and from the robot's start; each walks toward
    (``goal_x``, its own y). A human within ``respawn_radius`` of its goal respawns at the
    same height (clipped to the lane) at x = max(``respawn_x``, x_rear + 2 r_max), x_rear
    being the x of the rearmost other human and r_max the largest human or robot radius;
    its velocity is zeroed. Sampling raises ValueError when the humans' total disc area
    exceeds ``max_area_fraction`` of the lane.

    Attributes:
        lane_length: L (m).
        lane_height: H (m).
        min_gap: minimum edge-to-edge gap at sampling (m).
        goal_x: x of the humans' goals (m).
        respawn_radius: distance to the goal that triggers a respawn (m).
        respawn_x: smallest x a human respawns at (m).
        max_area_fraction: largest allowed ratio of total disc area to lane area.
    """

    lane_length: float = 14.0
    lane_height: float = 3.0
    min_gap: float = 0.1
    goal_x: float = -10.0
    respawn_radius: float = 3.0
    respawn_x: float = 7.0
    max_area_fraction: float = 0.4

    def __post_init__(self) -> None:
        super().__post_init__()
        for attr in ("lane_length", "lane_height", "respawn_radius", "max_area_fraction"):
            if not getattr(self, attr) > 0:
                raise ValueError(f"{attr} must be > 0, got {getattr(self, attr)!r}")
        if not self.min_gap >= 0:
            raise ValueError(f"min_gap must be >= 0, got {self.min_gap!r}")

    @property
    def robot_start(self) -> tuple[float, float]:
        """Robot start (m)."""
        return (-0.5 * self.lane_length + 1.0, 0.0)

    @property
    def robot_goal(self) -> tuple[float, float]:
        """Robot goal (m)."""
        return (0.5 * self.lane_length - 1.0, 0.0)

    def x_bounds(self, radius: float) -> tuple[float, float]:
        """Range (m) of the initial x of a human of ``radius`` (m)."""
        return (-0.5 * self.lane_length + radius, 0.5 * self.lane_length - radius)

    def check_capacity(self, n_humans: int, radius: np.ndarray) -> None:
        """Raise ValueError when the discs cover more than ``max_area_fraction`` of the lane."""
        super().check_capacity(n_humans, radius)
        area = float(math.pi * np.sum(np.square(radius)))
        lane = self.lane_length * self.lane_height
        if area > self.max_area_fraction * lane:
            raise ValueError(
                f"scenario {self.name!r}: n_humans={n_humans} humans cover {area:.2f} m^2, more "
                f"than {100 * self.max_area_fraction:g} % of the {self.lane_length:g} x "
                f"{self.lane_height:g} m lane ({self.max_area_fraction * lane:.2f} m^2)"
            )

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        half_h = 0.5 * self.lane_height
        placer = Placer(self.name, n, self.max_tries_per_human)
        placer.block(self.robot_start, self.robot_radius + self.min_gap)
        position = np.zeros((n, 2))
        for i in range(n):
            lo, hi = self.x_bounds(float(radius[i]))
            if lo > hi:
                raise ValueError(f"scenario {self.name!r}: a human of radius {radius[i]:g} m "
                                 f"does not fit in the lane x range")

            def propose(g: np.random.Generator, size: int, lo: float = lo, hi: float = hi
                        ) -> np.ndarray:
                return np.stack([g.uniform(lo, hi, size), g.uniform(-half_h, half_h, size)],
                                axis=1)

            position[i] = placer.place(i, float(radius[i]), propose, rng)
            placer.block(position[i], radius[i] + self.min_gap)
        goals = np.stack([np.full(n, float(self.goal_x)), position[:, 1]], axis=1)[:, None, :]
        return self._layout(self.robot_start, self.robot_goal, position, goals, radius, v_max)

    def trigger_distance(self, layout: Layout) -> np.ndarray:
        """Humans respawn within ``respawn_radius`` (m) of their goal."""
        return np.full(layout.n_humans, float(self.respawn_radius))

    def _update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
                rng: np.random.Generator) -> np.ndarray:
        n = layout.n_humans
        respawned = np.zeros(n, dtype=bool)
        if n == 0:
            return respawned
        respawn_lane(position, _NO_VELOCITY if velocity is None else velocity, layout.goal,
                     layout.goals, layout.radius, respawned, layout.robot_radius,
                     float(self.respawn_radius), float(self.respawn_x), float(self.goal_x),
                     0.5 * self.lane_height)
        return respawned
