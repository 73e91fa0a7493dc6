"""RC, robot crowding: static humans scattered over a square the robot must cross."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialzoo.scenarios.base import (
    Layout,
    Placer,
    Scenario,
    packing_limit,
    register_scenario,
)


@register_scenario("rc")
@dataclass(frozen=True)
class RobotCrowding(Scenario):
    """Robot crowding (spec "Scenarios: RC").

    Humans uniform in [-h, h]^2 (h = ``half_side``), static, each goal = its own start.
    Centres keep ``min_separation`` (and at least r_i + r_j) from each other and from the
    robot's start and goal. Robot (h - 1, 0) -> (-h - 1, 0), i.e. (6, 0) -> (-8, 0).

    Attributes:
        half_side: half the side of the square (m); the paper's "square of side 7 m"
            read as half-side 7.
        min_separation: minimum centre distance (m).
    """

    half_side: float = 7.0
    min_separation: float = 1.4

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.half_side > 0:
            raise ValueError(f"half_side must be > 0, got {self.half_side!r}")
        if not self.min_separation >= 0:
            raise ValueError(f"min_separation must be >= 0, got {self.min_separation!r}")

    @property
    def robot_start(self) -> tuple[float, float]:
        """Robot start (m)."""
        return (self.half_side - 1.0, 0.0)

    @property
    def robot_goal(self) -> tuple[float, float]:
        """Robot goal (m)."""
        return (-self.half_side - 1.0, 0.0)

    def check_capacity(self, n_humans: int, radius: np.ndarray) -> None:
        """Raise ValueError when ``n_humans`` centres at the separation cannot fit the square."""
        super().check_capacity(n_humans, radius)
        if n_humans == 0:
            return
        sep = max(self.min_separation, 2.0 * float(radius.max()))
        if sep <= 0:
            return
        limit = packing_limit((2.0 * self.half_side + sep) ** 2, sep)
        if n_humans > limit:
            raise ValueError(
                f"scenario {self.name!r}: n_humans={n_humans} cannot fit in the "
                f"{2 * self.half_side:g} m square at {sep:g} m separation (at most {limit})"
            )

    def _sample(self, n: int, rng: np.random.Generator, radius: np.ndarray,
                v_max: np.ndarray) -> Layout:
        h = float(self.half_side)
        placer = Placer(self.name, n, self.max_tries_per_human)
        for point in (self.robot_start, self.robot_goal):
            placer.block(point, self.robot_radius, self.min_separation)

        def propose(g: np.random.Generator, size: int) -> np.ndarray:
            return g.uniform(-h, h, size=(size, 2))

        position = np.zeros((n, 2))
        for i in range(n):
            position[i] = placer.place(i, float(radius[i]), propose, rng)
            placer.block(position[i], radius[i], self.min_separation)
        return self._layout(self.robot_start, self.robot_goal, position,
                            position[:, None, :].copy(), radius, v_max,
                            static=np.ones(n, dtype=bool))

    def _update(self, layout: Layout, position: np.ndarray, velocity: np.ndarray | None,
                rng: np.random.Generator) -> np.ndarray:
        return np.zeros(layout.n_humans, dtype=bool)
