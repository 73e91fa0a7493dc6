"""Static obstacles shared by every motion model.

Obstacles are given as plain dicts (the public format of :func:`socialzoo.sim.rollout`)::

    {"type": "circle", "center": (x, y), "radius": r}          # m
    {"type": "polygon", "vertices": [(x, y), ...]}             # counter-clockwise, closed
    {"type": "segment", "a": (x, y), "b": (x, y)}              # an open wall

and packed once into flat float64 arrays (:class:`PackedObstacles`) that the numba
kernels read. The force models take one force per obstacle from its closest boundary
point; ORCA (RVO2) only knows polygons, so circles are approximated there by a regular
polygon (:func:`circle_to_polygon`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np

#: Vertex count of the regular polygon that stands for a circle in ORCA (RVO2 knows only
#: polygons). The polygon is circumscribed, so an agent never overlaps the true circle.
CIRCLE_POLYGON_VERTICES = 16

OBSTACLE_TYPES = ("circle", "polygon", "segment")


@dataclass(frozen=True)
class PackedObstacles:
    """Obstacles as flat arrays.

    Attributes:
        circles: [C, 3] rows (cx, cy, radius) in m.
        edges: [E, 4] rows (ax, ay, bx, by) in m; polygons contribute their closed
            boundary, segments one edge.
        edge_owner: [E] int64 index of the polygon/segment each edge belongs to
            (0 .. n_polylines - 1), so a polygon yields one force from its closest edge.
        polyline_closed: [P] bool, True for polygons, False for segments.
        polygons: the CCW vertex arrays of every obstacle (circles as polygons), in
            input order, for polygon-based models (ORCA).
    """

    circles: np.ndarray
    edges: np.ndarray
    edge_owner: np.ndarray
    polyline_closed: np.ndarray
    polygons: tuple[np.ndarray, ...]

    @property
    def n_polylines(self) -> int:
        return int(self.polyline_closed.shape[0])

    def __len__(self) -> int:
        return int(self.circles.shape[0]) + self.n_polylines


def _point(value: object, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"obstacle {what} must be a finite (x, y) pair, got {value!r}")
    return arr


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace signed area in m^2 (positive for counter-clockwise vertices)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def circle_to_polygon(
    center: Sequence[float] | np.ndarray, radius: float, n_vertices: int = CIRCLE_POLYGON_VERTICES
) -> np.ndarray:
    """Regular CCW polygon circumscribing a circle (its edges touch the circle).

    Args:
        center: circle centre (m).
        radius: circle radius (m).
        n_vertices: number of vertices (>= 3).

    Returns:
        [n_vertices, 2] float64 vertices, counter-clockwise.
    """
    if n_vertices < 3:
        raise ValueError(f"a circle polygon needs at least 3 vertices, got {n_vertices}")
    c = np.asarray(center, dtype=np.float64)
    angles = 2.0 * np.pi * np.arange(n_vertices) / n_vertices
    circumradius = radius / np.cos(np.pi / n_vertices)
    return c + circumradius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


#: What :func:`_parse_one` returns: a circle's (centre [2], radius) or the [V, 2] vertices
#: of a polygon or segment.
_Parsed = tuple[np.ndarray, float] | np.ndarray


def _parse_one(obstacle: Mapping, index: int) -> tuple[str, _Parsed]:
    if not isinstance(obstacle, Mapping) or "type" not in obstacle:
        raise ValueError(f"obstacle {index} must be a dict with a 'type' key, got {obstacle!r}")
    kind = obstacle["type"]
    if kind == "circle":
        center = _point(obstacle.get("center"), f"{index} center")
        radius = float(obstacle.get("radius", np.nan))
        if not np.isfinite(radius) or radius <= 0.0:
            raise ValueError(f"obstacle {index}: circle radius must be > 0, got {radius!r}")
        return kind, (center, radius)
    if kind == "polygon":
        vertices = np.asarray(obstacle.get("vertices"), dtype=np.float64)
        if vertices.ndim != 2 or vertices.shape[1] != 2 or vertices.shape[0] < 3:
            raise ValueError(
                f"obstacle {index}: polygon needs >= 3 (x, y) vertices, got shape {vertices.shape}"
            )
        if not np.all(np.isfinite(vertices)):
            raise ValueError(f"obstacle {index}: polygon vertices must be finite")
        if signed_area(vertices) <= 0.0:
            raise ValueError(
                f"obstacle {index}: polygon vertices must be counter-clockwise "
                f"(signed area {signed_area(vertices):.3g} m^2)"
            )
        return kind, vertices
    if kind == "segment":
        a = _point(obstacle.get("a"), f"{index} a")
        b = _point(obstacle.get("b"), f"{index} b")
        if np.array_equal(a, b):
            raise ValueError(f"obstacle {index}: segment end points coincide at {a.tolist()}")
        return kind, np.stack([a, b])
    raise ValueError(f"obstacle {index}: unknown type {kind!r}; expected one of {OBSTACLE_TYPES}")


def pack_obstacles(obstacles: Sequence[Mapping] | PackedObstacles | None) -> PackedObstacles:
    """Validate obstacle dicts and pack them into :class:`PackedObstacles`.

    Raises:
        ValueError: naming the offending obstacle (unknown type, clockwise polygon,
            non-positive radius, non-finite coordinates, degenerate segment).
    """
    if isinstance(obstacles, PackedObstacles):
        return obstacles
    if not obstacles:
        return NO_OBSTACLES
    circles: list[tuple[float, float, float]] = []
    edges: list[tuple[float, float, float, float]] = []
    owner: list[int] = []
    closed: list[bool] = []
    polygons: list[np.ndarray] = []
    for index, obstacle in enumerate(obstacles or ()):
        kind, data = _parse_one(obstacle, index)
        if kind == "circle":
            center, radius = cast(tuple[np.ndarray, float], data)
            circles.append((center[0], center[1], radius))
            polygons.append(circle_to_polygon(center, radius))
            continue
        vertices = cast(np.ndarray, data)
        n = vertices.shape[0]
        n_edges = n if kind == "polygon" else 1
        for k in range(n_edges):
            a, b = vertices[k], vertices[(k + 1) % n]
            edges.append((a[0], a[1], b[0], b[1]))
            owner.append(len(closed))
        closed.append(kind == "polygon")
        polygons.append(vertices.copy())
    return PackedObstacles(
        circles=np.asarray(circles, dtype=np.float64).reshape(-1, 3),
        edges=np.asarray(edges, dtype=np.float64).reshape(-1, 4),
        edge_owner=np.asarray(owner, dtype=np.int64),
        polyline_closed=np.asarray(closed, dtype=np.bool_),
        polygons=tuple(polygons),
    )


#: The shared empty obstacle set (packing nothing always returns this object).
NO_OBSTACLES = PackedObstacles(
    circles=np.zeros((0, 3)),
    edges=np.zeros((0, 4)),
    edge_owner=np.zeros(0, dtype=np.int64),
    polyline_closed=np.zeros(0, dtype=np.bool_),
    polygons=(),
)
