"""Episode generators for social navigation: where the robot and the humans start, where
they go, and the per-step rules (goal lists, respawns, new goals). Units: m, s, rad.

Registered scenarios: "cc" (circular crossing), "pt" (parallel traffic), "hs" (CC or PT
with probability 1/2), "pet" (perpendicular traffic), "rc" (robot crowding, static
humans), "cn" (crowd navigation, random goals), "ccso" (CC with three static discs)::

    sc = make_scenario("cc", circle_radius=7.0)
    layout = sc.sample(5, np.random.default_rng(1000))
    respawned = sc.update(layout, position, velocity, rng)  # after every 0.25 s robot step
"""

from socialzoo.scenarios.base import (
    SCENARIOS,
    Layout,
    Obstacle,
    Scenario,
    advance_goal_lists,
    make_scenario,
    register_scenario,
)
from socialzoo.scenarios.cc import CircularCrossing
from socialzoo.scenarios.ccso import CircularCrossingStaticObstacles
from socialzoo.scenarios.cn import CrowdNavigation
from socialzoo.scenarios.hs import HybridScenario
from socialzoo.scenarios.pet import PerpendicularTraffic
from socialzoo.scenarios.pt import ParallelTraffic
from socialzoo.scenarios.rc import RobotCrowding

__all__ = [
    "SCENARIOS",
    "CircularCrossing",
    "CircularCrossingStaticObstacles",
    "CrowdNavigation",
    "HybridScenario",
    "Layout",
    "Obstacle",
    "ParallelTraffic",
    "PerpendicularTraffic",
    "RobotCrowding",
    "Scenario",
    "advance_goal_lists",
    "make_scenario",
    "register_scenario",
]
