"""PeT, perpendicular traffic: the PT crowd, crossed by the robot along -y."""

from __future__ import annotations

from dataclasses import dataclass

from socialzoo.scenarios.base import register_scenario
from socialzoo.scenarios.pt import ParallelTraffic


@register_scenario("pet")
@dataclass(frozen=True)
class PerpendicularTraffic(ParallelTraffic):
    """Perpendicular traffic (spec "Scenarios: PeT").

    The PT crowd and rules (goal (-10, y), respawn, min gap, area limit) on the lane
    x ~ U[-L/2 + shift, L/2 + shift] = U[-6, 8], y ~ U[-1.5, 1.5]; the robot crosses it
    from (0, L/2) to (0, -L/2), i.e. (0, 7) -> (0, -7).

    Attributes:
        lane_x_shift: offset of the lane's x range relative to PT (m).
    """

    lane_x_shift: float = 1.0

    @property
    def robot_start(self) -> tuple[float, float]:
        """Robot start (m)."""
        return (0.0, 0.5 * self.lane_length)

    @property
    def robot_goal(self) -> tuple[float, float]:
        """Robot goal (m)."""
        return (0.0, -0.5 * self.lane_length)

    def x_bounds(self, radius: float) -> tuple[float, float]:
        """Range (m) of the initial x of a human (centre uniform over the lane range)."""
        half = 0.5 * self.lane_length
        return (-half + self.lane_x_shift, half + self.lane_x_shift)
