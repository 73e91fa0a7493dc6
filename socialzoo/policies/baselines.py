"""Robot policies that need no training: the study's BP, SSP and ORCA-robot baselines.

The robot's neighbours are the humans and then the K static obstacles it sees
(:mod:`socialzoo.envs.observations`); BP ignores both, SSP stops near either, the ORCA
robot avoids the humans reciprocally and the obstacles as RVO2 obstacle lines.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.observations import (
    HUMAN_POSITION,
    HUMAN_RADIUS,
    HUMAN_VELOCITY,
    ROBOT_GOAL,
    ROBOT_POSITION,
    ROBOT_RADIUS,
    ROBOT_V_MAX,
    ROBOT_VELOCITY,
)
from socialzoo.policies.base import (
    RobotObservation,
    RobotPolicy,
    goal_velocity,
    register_policy,
    robot_parts,
    surface_distances,
)
from socialzoo.sim.obstacles import circle_to_polygon
from socialzoo.sim.orca import ORCA_DEFAULTS
from socialzoo.sim.orca_obstacles import OrcaObstacles, build_orca_obstacles


@register_policy("bp")
class BlindPolicy(RobotPolicy):
    """BP: straight to the goal at v_max, blind by definition: it ignores the humans and
    the static obstacles."""

    def act(self, observation: RobotObservation) -> np.ndarray:
        return goal_velocity(robot_parts(observation)[0])


@register_policy("ssp")
class SimpleSafetyPolicy(RobotPolicy):
    """SSP: like BP, but stands still while any neighbour, a human or a static obstacle,
    is closer than ``safety_distance`` (surface distance, m; the study's 0.2 m)."""

    def __init__(self, safety_distance: float = 0.2) -> None:
        if not safety_distance >= 0:
            raise ValueError(f"safety_distance must be >= 0 (m), got {safety_distance!r}")
        self.safety_distance = float(safety_distance)

    def act(self, observation: RobotObservation) -> np.ndarray:
        gaps = surface_distances(observation)
        if gaps.size and gaps.min() < self.safety_distance:
            return np.zeros(2)
        return goal_velocity(robot_parts(observation)[0])


@register_policy("orca")
class OrcaRobotPolicy(RobotPolicy):
    """ORCA robot: our ORCA solver (RVO2 semantics) toward the goal, the observed humans
    as its neighbours; it takes half of each avoidance, assuming the humans reciprocate.

    The preferred velocity is the reference's: toward the goal, v_max times the unit vector
    (the raw offset times v_max within 1 m). The obstacle rows of the observation (the
    last ``config.n_obstacle_rows``) become RVO2 obstacle lines: a disc its circumscribed
    regular polygon, as ORCA humans see discs (:func:`~socialzoo.sim.circle_to_polygon`);
    a wall's closest point (radius 0) the tangent there, a segment
    through it perpendicular to the robot's line of sight, reaching ``time_horizon_obst *
    v_max + r`` (m) to each side, beyond every obstacle line the solver considers (exact
    for a straight wall and a convex polygon's nearest side).

    Args:
        safety_space: extra radius (m) for every agent in the solver (CrowdNav's).
        time_step: solver time step (s), the robot decision period by default.
        params: ORCA solver parameters by name (neighbour distance, horizons, ...).
    """

    def __init__(self, safety_space: float = 0.0, time_step: float | None = None,
                 params: Mapping[str, object] | None = None) -> None:
        from socialzoo.sim.orca import orca_velocity

        if not safety_space >= 0:
            raise ValueError(f"safety_space must be >= 0 (m), got {safety_space!r}")
        self._solve = orca_velocity
        self.safety_space = float(safety_space)
        self.time_step = time_step
        self.params = dict(params or {})
        self._horizon_obst = float(self.params.get("time_horizon_obst",
                                                   ORCA_DEFAULTS["time_horizon_obst"]))
        self._discs: tuple[bytes, OrcaObstacles | None] = (b"", None)
        self._n_obstacles = 0

    def reset(self, config: EnvConfig, seed: int | None = None) -> None:
        super().reset(config, seed)
        self._n_obstacles = config.n_obstacle_rows

    def _obstacles(self, rows: np.ndarray, robot: np.ndarray) -> OrcaObstacles | None:
        """RVO2 obstacles of the obstacle rows [K, 7] (None without any)."""
        if rows.shape[0] == 0:
            return None
        walls = rows[:, HUMAN_RADIUS] <= 0.0
        if not walls.any():  # discs only: fixed over an episode, built once
            key = rows.tobytes()
            if self._discs[0] != key:
                self._discs = (key, build_orca_obstacles(_disc_polygons(rows)))
            return self._discs[1]
        polygons = _disc_polygons(rows[~walls])
        position = robot[ROBOT_POSITION]
        reach = self._horizon_obst * float(robot[ROBOT_V_MAX]) + float(robot[ROBOT_RADIUS])
        for point in rows[walls][:, HUMAN_POSITION]:
            normal = point - position
            length = float(np.hypot(normal[0], normal[1]))
            if length < 1e-9:  # on the wall: no direction to turn the tangent by
                continue
            tangent = np.array([-normal[1], normal[0]]) / length
            polygons.append(np.stack([point - reach * tangent, point + reach * tangent]))
        return build_orca_obstacles(polygons)

    def act(self, observation: RobotObservation) -> np.ndarray:
        robot, neighbours = (part.astype(np.float64) for part in robot_parts(observation))
        split = neighbours.shape[0] - self._n_obstacles
        if split < 0:
            raise ValueError(f"the observation holds {neighbours.shape[0]} neighbour rows, "
                             f"fewer than the env's {self._n_obstacles} obstacle rows")
        humans = neighbours[:split]
        obstacles = self._obstacles(neighbours[split:], robot)
        v_max = float(robot[ROBOT_V_MAX])
        offset = robot[ROBOT_GOAL] - robot[ROBOT_POSITION]
        distance = float(np.hypot(offset[0], offset[1]))
        pref = v_max * offset / max(distance, 1.0)
        dt = self.time_step if self.time_step is not None else self.config.robot_step
        return self._solve(robot[ROBOT_POSITION], robot[ROBOT_VELOCITY], pref,
                           float(robot[ROBOT_RADIUS]), v_max, humans[:, HUMAN_POSITION],
                           humans[:, HUMAN_VELOCITY], humans[:, HUMAN_RADIUS],
                           obstacles=obstacles, dt=dt, params=self.params,
                           safety_space=self.safety_space)


def _disc_polygons(rows: np.ndarray) -> list[np.ndarray]:
    """The circumscribed polygons of disc rows [M, 7] (centre, radius > 0)."""
    return [circle_to_polygon(row[HUMAN_POSITION], float(row[HUMAN_RADIUS])) for row in rows]
