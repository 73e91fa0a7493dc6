"""CCSO, circular crossing with static obstacles: CC plus three static discs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from socialzoo.scenarios.base import Layout, Obstacle, register_scenario
from socialzoo.scenarios.cc import CircularCrossing


@register_scenario("ccso")
@dataclass(frozen=True)
class CircularCrossingStaticObstacles(CircularCrossing):
    """CC plus ``n_obstacles`` static discs (spec "Scenarios: CCSO").

    Disc i (0-based) has radius ~ U[radius_min, radius_max] and its centre on the
    ``ring_radius`` circle at angle (pi / n_obstacles)(-0.5 + 2 i) + U(-angle_jitter,
    angle_jitter), plus a U[-position_jitter, position_jitter]^2 offset. With the
    defaults: 3 discs of radius U[0.8, 1.2] m on the r = 4 m circle at -pi/6, pi/2, 7 pi/6
    (+- pi/12), total area in about [6, 14] m^2. Discs keep ``obstacle_clearance`` from
    each other and from the robot's start and goal (redrawn otherwise). Humans follow the
    CC rules and keep ``obstacle_clearance`` edge to edge from the discs, both at their
    start and at their goal (the mirrored start).

    Attributes:
        n_obstacles: number of discs.
        ring_radius: radius of the circle the disc centres lie on (m).
        obstacle_radius_min, obstacle_radius_max: disc radius range (m).
        angle_jitter: half-width of the uniform angular offset (rad).
        position_jitter: half-width of the uniform square offset of the centre (m).
        obstacle_clearance: edge-to-edge clearance of humans and robot from the discs (m).
    """

    n_obstacles: int = 3
    ring_radius: float = 4.0
    obstacle_radius_min: float = 0.8
    obstacle_radius_max: float = 1.2
    angle_jitter: float = math.pi / 12.0
    position_jitter: float = 0.1
    obstacle_clearance: float = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (isinstance(self.n_obstacles, int) and self.n_obstacles >= 0):
            raise ValueError(f"n_obstacles must be an integer >= 0, got {self.n_obstacles!r}")
        if not 0 < self.obstacle_radius_min <= self.obstacle_radius_max:
            raise ValueError(
                "need 0 < obstacle_radius_min <= obstacle_radius_max, got "
                f"{self.obstacle_radius_min!r}, {self.obstacle_radius_max!r}"
            )
        for attr in ("ring_radius", "angle_jitter", "position_jitter", "obstacle_clearance"):
            if not getattr(self, attr) >= 0:
                raise ValueError(f"{attr} must be >= 0, got {getattr(self, attr)!r}")

    def obstacle_count(self) -> int:
        """The ``n_obstacles`` discs of every layout."""
        return self.n_obstacles

    def _sample_discs(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Centres [M, 2] (m) and radii [M] (m) of the static discs."""
        k = self.n_obstacles
        centers, radii = np.zeros((k, 2)), np.zeros(k)
        robot = np.array([self.robot_start, self.robot_goal])
        for i in range(k):
            base = (math.pi / k) * (-0.5 + 2.0 * i)
            for _ in range(self.max_tries_per_human):
                angle = base + rng.uniform(-self.angle_jitter, self.angle_jitter)
                center = self.ring_radius * np.array([math.cos(angle), math.sin(angle)])
                center = center + rng.uniform(-self.position_jitter, self.position_jitter, 2)
                r = rng.uniform(self.obstacle_radius_min, self.obstacle_radius_max)
                clear_robot = np.all(np.linalg.norm(robot - center, axis=1)
                                     >= r + self.robot_radius + self.obstacle_clearance)
                clear_discs = np.all(np.linalg.norm(centers[:i] - center, axis=1)
                                     >= r + radii[:i] + self.obstacle_clearance)
                if clear_robot and clear_discs:
                    centers[i], radii[i] = center, r
                    break
            else:
                raise ValueError(
                    f"scenario {self.name!r}: cannot place static disc {i} clear of the robot "
                    f"and the other discs after {self.max_tries_per_human} tries"
                )
        return centers, radii

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        centers, radii = self._sample_discs(rng)
        placer = self._placer(n)
        for c, r in zip(centers, radii, strict=True):
            placer.block(c, r + self.obstacle_clearance)
            placer.block(-c, r + self.obstacle_clearance)  # keeps the goal -p clear too
        position = self._place_crowd(n, rng, radius, placer)
        goals = np.stack([-position, position], axis=1)
        obstacles: list[Obstacle] = [
            {"type": "circle", "center": (float(c[0]), float(c[1])), "radius": float(r)}
            for c, r in zip(centers, radii, strict=True)
        ]
        return self._layout(self.robot_start, self.robot_goal, position, goals, radius, v_max,
                            obstacles=obstacles)
