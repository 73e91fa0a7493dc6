"""Static obstacles as RVO2 sees them: linked obstacle vertices and their k-d tree.

RVO2 stores an obstacle polygon as a cyclic list of vertices; vertex k stands for the
edge from it to its successor, with the unit direction of that edge and a convexity
flag. A 2-vertex obstacle (our "segment") is the closed loop a -> b -> a, both vertices
convex. ``processObstacles`` then builds a binary space partition over the edges: each
node splits the plane along one edge (chosen to minimise the larger side), and edges
that straddle the splitting line are cut in two, which adds a (convex) vertex. The
agents query that tree, and the order in which they visit it fixes the order of
equally distant obstacle neighbours, so we rebuild the very same tree.

The tree is built once per obstacle set, here in Python and float64 (RVO2: float32).
Consecutive duplicate vertices (zero-length edges, which RVO2 would turn into NaN
directions) are dropped first.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.orca_lp import RVO_EPSILON


@dataclass(frozen=True)
class OrcaObstacles:
    """RVO2 obstacle vertices and their tree, as arrays for the numba kernels.

    Attributes:
        geom: [V, 4] float64 rows (x, y, ux, uy): vertex position (m) and unit
            direction of the edge to the next vertex.
        link: [V, 3] int64 rows (next, previous, convex) vertex indices / 0-1 flag.
        tree: [V, 3] int64 rows (vertex, left child, right child) of the obstacle tree,
            children -1 when absent; row 0 is the root. Every vertex (split vertices
            included) is the splitting edge of exactly one node.
    """

    geom: np.ndarray
    link: np.ndarray
    tree: np.ndarray

    @property
    def n_vertices(self) -> int:
        return int(self.geom.shape[0])


def _left_of(ax, ay, bx, by, cx, cy):
    """RVO2's leftOf(a, b, c) = det(a - c, b - a): > 0 when c is left of a -> b."""
    return (ax - cx) * (by - ay) - (ay - cy) * (bx - ax)


def _clean_polygon(vertices: np.ndarray) -> np.ndarray:
    keep = [v for k, v in enumerate(vertices) if not np.array_equal(v, vertices[k - 1])]
    return np.asarray(keep, dtype=np.float64).reshape(-1, 2)


def build_orca_obstacles(polygons: Sequence[np.ndarray]) -> OrcaObstacles:
    """Build RVO2's obstacle vertices and tree from CCW vertex lists (m).

    Args:
        polygons: vertex arrays [n_k, 2] in RVO2 order (counter-clockwise polygons,
            2-vertex segments), e.g. ``PackedObstacles.polygons``.
    """
    points: list[list[float]] = []
    nxt: list[int] = []
    prv: list[int] = []
    unit: list[list[float]] = []
    convex: list[bool] = []
    for raw in polygons:
        verts = _clean_polygon(np.asarray(raw, dtype=np.float64))
        n = verts.shape[0]
        if n < 2:
            continue
        base = len(points)
        for i in range(n):
            a = verts[i]
            b = verts[(i + 1) % n]
            e = b - a
            length = float(np.sqrt(e[0] * e[0] + e[1] * e[1]))
            points.append([float(a[0]), float(a[1])])
            nxt.append(base + (i + 1) % n)
            prv.append(base + (i - 1) % n)
            inv = 1.0 / length
            unit.append([float(e[0]) * inv, float(e[1]) * inv])
            if n == 2:
                convex.append(True)
            else:
                c = verts[i - 1]
                convex.append(_left_of(c[0], c[1], a[0], a[1], b[0], b[1]) >= 0.0)

    nodes: list[list[int]] = []

    def split_counts(ids: list[int], i: int) -> tuple[np.ndarray, np.ndarray]:
        a = points[i]
        b = points[nxt[i]]
        others = [j for j in ids if j != i]
        c1 = np.array([points[j] for j in others]).reshape(-1, 2)
        c2 = np.array([points[nxt[j]] for j in others]).reshape(-1, 2)
        l1 = _left_of(a[0], a[1], b[0], b[1], c1[:, 0], c1[:, 1])
        l2 = _left_of(a[0], a[1], b[0], b[1], c2[:, 0], c2[:, 1])
        return l1, l2

    def build(ids: list[int]) -> int:
        if not ids:
            return -1
        best_key = (len(ids), len(ids))
        best = 0
        for pos, i in enumerate(ids):
            l1, l2 = split_counts(ids, i)
            left = (l1 >= -RVO_EPSILON) & (l2 >= -RVO_EPSILON)
            right = ~left & (l1 <= RVO_EPSILON) & (l2 <= RVO_EPSILON)
            both = ~left & ~right
            n_left = int(left.sum() + both.sum())
            n_right = int(right.sum() + both.sum())
            key = (max(n_left, n_right), min(n_left, n_right))
            if key < best_key:
                best_key = key
                best = pos
        i = ids[best]
        a = points[i]
        b = points[nxt[i]]
        left_ids: list[int] = []
        right_ids: list[int] = []
        for j in ids:
            if j == i:
                continue
            j2 = nxt[j]
            c1 = points[j]
            c2 = points[j2]
            l1 = _left_of(a[0], a[1], b[0], b[1], c1[0], c1[1])
            l2 = _left_of(a[0], a[1], b[0], b[1], c2[0], c2[1])
            if l1 >= -RVO_EPSILON and l2 >= -RVO_EPSILON:
                left_ids.append(j)
            elif l1 <= RVO_EPSILON and l2 <= RVO_EPSILON:
                right_ids.append(j)
            else:  # edge j straddles the line of edge i: cut it there
                ex, ey = b[0] - a[0], b[1] - a[1]
                t = (ex * (c1[1] - a[1]) - ey * (c1[0] - a[0])) / (
                    ex * (c1[1] - c2[1]) - ey * (c1[0] - c2[0])
                )
                new = len(points)
                points.append([c1[0] + t * (c2[0] - c1[0]), c1[1] + t * (c2[1] - c1[1])])
                nxt.append(j2)
                prv.append(j)
                unit.append(list(unit[j]))
                convex.append(True)
                nxt[j] = new
                prv[j2] = new
                if l1 > 0.0:
                    left_ids.append(j)
                    right_ids.append(new)
                else:
                    right_ids.append(j)
                    left_ids.append(new)
        node = len(nodes)
        nodes.append([i, -1, -1])
        nodes[node][1] = build(left_ids)
        nodes[node][2] = build(right_ids)
        return node

    build(list(range(len(points))))
    n = len(points)
    geom = np.zeros((n, 4))
    link = np.zeros((n, 3), dtype=np.int64)
    if n:
        geom[:, :2] = points
        geom[:, 2:] = unit
        link[:, 0] = nxt
        link[:, 1] = prv
        link[:, 2] = convex
    tree = np.asarray(nodes, dtype=np.int64).reshape(-1, 3)
    return OrcaObstacles(
        geom=np.ascontiguousarray(geom),
        link=np.ascontiguousarray(link),
        tree=np.ascontiguousarray(tree),
    )


_CACHE: dict[int, tuple[weakref.ref, OrcaObstacles]] = {}


def orca_obstacles(obstacles: PackedObstacles | OrcaObstacles | None) -> OrcaObstacles:
    """The RVO2 obstacle structure of packed obstacles (built once per object, cached)."""
    if isinstance(obstacles, OrcaObstacles):
        return obstacles
    if obstacles is None:
        return build_orca_obstacles(())
    key = id(obstacles)
    hit = _CACHE.get(key)
    if hit is not None and hit[0]() is obstacles:
        return hit[1]
    built = build_orca_obstacles(obstacles.polygons)
    for stale in [k for k, (ref, _) in _CACHE.items() if ref() is None]:
        del _CACHE[stale]
    _CACHE[key] = (weakref.ref(obstacles), built)
    return built
