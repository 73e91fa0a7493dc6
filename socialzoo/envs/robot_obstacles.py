"""The robot's view of the static obstacles: one neighbour row per obstacle, and whether
its straight path in a step touched one.

A disc's row is its centre and radius (velocity 0); a polygon's or a segment's row is its
boundary point closest to the robot (radius 0), refreshed with every observation
(:mod:`socialzoo.envs.observations`).
"""

from __future__ import annotations

import numpy as np

from socialzoo.envs.kernels import closest_boundary_points
from socialzoo.envs.observations import AGENT_SIZE, HUMAN_POSITION, HUMAN_RADIUS
from socialzoo.sim.obstacles import PackedObstacles


class ObstacleRows:
    """The K obstacle rows [B, K, 7] of B episodes."""

    def __init__(self, batch_size: int, k: int) -> None:
        self.k = k
        self.rows = np.zeros((batch_size, k, AGENT_SIZE))
        # episode -> (edges, row of each edge) of its polygons and segments
        self._polylines: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def set(self, index: int, packed: PackedObstacles, scenario: str) -> None:
        """Episode ``index``'s rows from its new layout: each disc's centre and radius; the
        polygons and segments get their closest points with each observation."""
        k = self.k
        if len(packed) != k:
            raise ValueError(
                f"scenario {scenario!r} declares {k} static obstacle(s) "
                f"(obstacle_count()) but its layout holds {len(packed)}: the robot observes "
                "one row per obstacle, so the count must be the same in every episode "
                "(override Scenario.obstacle_count, or set robot_sees_obstacles=False)"
            )
        rows = self.rows[index]
        rows[:] = 0.0
        discs = packed.circles.shape[0]
        rows[:discs, HUMAN_POSITION] = packed.circles[:, :2]
        rows[:discs, HUMAN_RADIUS] = packed.circles[:, 2]
        if packed.n_polylines:
            self._polylines[index] = (packed.edges, discs + packed.edge_owner)
        else:
            self._polylines.pop(index, None)

    def current(self, robot_position: np.ndarray) -> np.ndarray:
        """The rows [B, K, 7] for the robots' positions [B, 2] (the internal buffer)."""
        rows = self.rows
        for b, (edges, row) in self._polylines.items():
            closest_boundary_points(robot_position[b], edges, row, rows[b])
        return rows


def robot_obstacle_hits(
    obstacles: list[PackedObstacles], start: np.ndarray, end: np.ndarray, radius: np.ndarray
) -> np.ndarray | None:
    """[B] whether each robot's straight path from ``start`` to ``end`` ([B, 2] m; radius
    [B] m) touched a static obstacle of its episode (None when no episode has obstacles)."""
    if all(len(packed) == 0 for packed in obstacles):
        return None
    hit = np.zeros(len(obstacles), dtype=bool)
    for b, packed in enumerate(obstacles):
        if len(packed) == 0:
            continue
        r = radius[b]
        if packed.circles.shape[0]:
            d = _segment_point_distance(start[b], end[b], packed.circles[:, :2])
            hit[b] |= bool(np.any(d < packed.circles[:, 2] + r))
        if packed.edges.shape[0]:
            d = _segment_segment_distance(start[b], end[b], packed.edges)
            hit[b] |= bool(np.any(d < r))
    return hit


def _segment_point_distance(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance (m) of each point [K, 2] to the segment ab."""
    return _points_segments_distance(points, a[None], b[None])


def _points_segments_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise distance (m) of points p [K, 2] to segments a -> b [K, 2] (broadcast)."""
    ab = b - a
    length2 = np.sum(ab * ab, axis=-1)
    s = np.sum((p - a) * ab, axis=-1) / np.where(length2 > 0, length2, 1.0)
    s = np.clip(np.where(length2 > 0, s, 0.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[..., None] * ab), axis=-1)


def _segment_segment_distance(a: np.ndarray, b: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Distance (m) between the segment ab and each edge row (cx, cy, dx, dy) of [E, 4]."""
    c, d = edges[:, :2], edges[:, 2:]
    dist = np.minimum.reduce(
        [
            _points_segments_distance(c, a, b),
            _points_segments_distance(d, a, b),
            _points_segments_distance(a, c, d),
            _points_segments_distance(b, c, d),
        ]
    )

    def side(p, q, r):
        return np.sign(
            (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
            - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        )

    crosses = (side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)
    return np.where(crosses, 0.0, dist)
