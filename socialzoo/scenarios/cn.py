"""CN, crowd navigation: humans wander inside a circle chasing random goals."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from socialzoo.scenarios.base import (
    Layout,
    Placer,
    Scenario,
    packing_limit,
    register_scenario,
)
from socialzoo.sim.libm import atan2


@register_scenario("cn")
@dataclass(frozen=True)
class CrowdNavigation(Scenario):
    """Crowd navigation (spec "Scenarios: CN").

    Humans at angle ~ U[0, 2 pi), distance ~ U[0, R] from the centre (denser in the
    middle); centres keep ``min_separation`` (and at least r_i + r_j) from each other and
    from the robot's start. First goal on the r = R circle at the human's own angle
    + U(-spread, spread). A human within its radius of its goal gets a new goal at the
    previous goal's angle + U(-spread, spread), distance ~ U[0, R].
    Robot (0, -R) -> (0, R).

    Attributes:
        circle_radius: R (m).
        min_separation: minimum centre distance at sampling (m).
        goal_spread: half-width of the goal's angular offset (rad).
    """

    circle_radius: float = 7.0
    min_separation: float = 0.6
    goal_spread: float = math.pi / 4.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.circle_radius > 0:
            raise ValueError(f"circle_radius must be > 0, got {self.circle_radius!r}")
        if not self.min_separation >= 0:
            raise ValueError(f"min_separation must be >= 0, got {self.min_separation!r}")
        if not self.goal_spread >= 0:
            raise ValueError(f"goal_spread must be >= 0, got {self.goal_spread!r}")

    @property
    def robot_start(self) -> tuple[float, float]:
        """Robot start (0, -R) (m)."""
        return (0.0, -float(self.circle_radius))

    @property
    def robot_goal(self) -> tuple[float, float]:
        """Robot goal (0, R) (m)."""
        return (0.0, float(self.circle_radius))

    def check_capacity(self, n_humans: int, radius: np.ndarray) -> None:
        """Raise ValueError when ``n_humans`` centres at the separation cannot fit the disc."""
        super().check_capacity(n_humans, radius)
        if n_humans == 0:
            return
        sep = max(self.min_separation, 2.0 * float(radius.max()))
        if sep <= 0:
            return
        limit = packing_limit(math.pi * (self.circle_radius + 0.5 * sep) ** 2, sep)
        if n_humans > limit:
            raise ValueError(
                f"scenario {self.name!r}: n_humans={n_humans} cannot fit in the "
                f"r = {self.circle_radius:g} m disc at {sep:g} m separation (at most {limit})"
            )

    def _polar(self, angle: np.ndarray, distance: np.ndarray) -> np.ndarray:
        return distance[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        placer = Placer(self.name, n, self.max_tries_per_human)
        placer.block(self.robot_start, self.robot_radius, self.min_separation)

        def propose(g: np.random.Generator, size: int) -> np.ndarray:
            angle = g.uniform(0.0, 2.0 * math.pi, size)
            return self._polar(angle, g.uniform(0.0, self.circle_radius, size))

        position = np.zeros((n, 2))
        for i in range(n):
            position[i] = placer.place(i, float(radius[i]), propose, rng)
            placer.block(position[i], radius[i], self.min_separation)
        angle = atan2(position[:, 1], position[:, 0])
        angle = angle + rng.uniform(-self.goal_spread, self.goal_spread, n)
        goals = self._polar(angle, np.full(n, float(self.circle_radius)))[:, None, :]
        return self._layout(self.robot_start, self.robot_goal, position, goals, radius, v_max)

    def _update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
                rng: np.random.Generator) -> np.ndarray:
        n = layout.n_humans
        if n == 0:
            return np.zeros(0, dtype=bool)
        arrived = np.linalg.norm(position - layout.goal, axis=1) <= layout.radius
        k = int(arrived.sum())
        if k:
            old = layout.goal[arrived]
            angle = atan2(old[:, 1], old[:, 0])
            angle = angle + rng.uniform(-self.goal_spread, self.goal_spread, k)
            new = self._polar(angle, rng.uniform(0.0, self.circle_radius, k))
            layout.goal[arrived] = new
            layout.goals[arrived, 0] = new
        return np.zeros(n, dtype=bool)
