"""Social-force terms shared by SFM and HSFM (numba kernels, float64, SI units).

Equations (reference study, Helbing's SFM with Guo's tangential term):

* desired force       f_d = m (v_d - v) / tau
* pair force on i     x = r_ij - d_ij,  n = (p_i - p_j) / d_ij,  t = (-n_y, n_x),
                      dv = (v_j - v_i) . t
                      f = (A e^{x/B} + k1 max(0, x)) n + (C e^{x/D} + k2 max(0, x) dv) t
* obstacle force      w = closest boundary point, n = (p - w)/|p - w|, t = (-n_y, n_x),
                      x = r - |p - w|,  dv = -(v . t)
                      f = (A e^{x/B} + k1 max(0, x)) n + (-C e^{x/D} - k2 max(0, x)) dv t

The obstacle tangential term is written as the reference software computes it (its
``C e^{x/D}`` part is multiplied by ``dv`` too, unlike the pair force).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from socialzoo.sim.fastexp import exp

#: Distances below this (m) are treated as coincident: the pair/obstacle direction
#: is then undefined and the force falls back to a fixed direction (+x), which only
#: happens for agents placed exactly on top of each other.
COINCIDENT_EPS = 1e-12

TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, inline="always", error_model="numpy")
def pair_force(pix, piy, vix, viy, pjx, pjy, vjx, vjy, r_ij, a, b, c, d, k1, k2):
    """Repulsive force (N) of agent j on agent i; f_ji = -f_ij exactly."""
    dx = pix - pjx
    dy = piy - pjy
    dist = math.sqrt(dx * dx + dy * dy)
    if dist > COINCIDENT_EPS:
        nx = dx / dist
        ny = dy / dist
    else:
        nx = 1.0
        ny = 0.0
    tx = -ny
    ty = nx
    x = r_ij - dist
    overlap = x if x > 0.0 else 0.0
    dv_t = (vjx - vix) * tx + (vjy - viy) * ty
    radial = a * exp(x / b) + k1 * overlap
    tangential = c * exp(x / d) + k2 * overlap * dv_t
    return radial * nx + tangential * tx, radial * ny + tangential * ty


@nb.njit(cache=True, inline="always", error_model="numpy")
def _boundary_force(px, py, vx, vy, wx, wy, signed_dist, radius, a, b, c, d, k1, k2):
    """Force from boundary point w at signed distance (negative: agent centre inside)."""
    dx = px - wx
    dy = py - wy
    dist = math.sqrt(dx * dx + dy * dy)
    if dist > COINCIDENT_EPS:
        nx = dx / dist
        ny = dy / dist
    else:
        nx = 1.0
        ny = 0.0
    if signed_dist < 0.0:  # centre inside the obstacle: push outwards
        nx = -nx
        ny = -ny
    tx = -ny
    ty = nx
    x = radius - signed_dist
    overlap = x if x > 0.0 else 0.0
    dv = -(vx * tx + vy * ty)
    radial = a * exp(x / b) + k1 * overlap
    tangential = (-c * exp(x / d) - k2 * overlap) * dv
    return radial * nx + tangential * tx, radial * ny + tangential * ty


@nb.njit(cache=True, inline="always", error_model="numpy")
def closest_point_on_segment(px, py, ax, ay, bx, by):
    """Closest point (x, y) to p on segment ab, and its squared distance (m^2)."""
    ex = bx - ax
    ey = by - ay
    length2 = ex * ex + ey * ey
    s = ((px - ax) * ex + (py - ay) * ey) / length2
    if s < 0.0:
        s = 0.0
    elif s > 1.0:
        s = 1.0
    wx = ax + s * ex
    wy = ay + s * ey
    return wx, wy, (px - wx) * (px - wx) + (py - wy) * (py - wy)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _inside_polygon(px, py, edges, start, stop):
    """Even-odd test for a point against the closed polygon made of edges[start:stop]."""
    inside = False
    for e in range(start, stop):
        ay = edges[e, 1]
        by = edges[e, 3]
        if (ay > py) != (by > py):
            ax = edges[e, 0]
            bx = edges[e, 2]
            x_cross = ax + (py - ay) * (bx - ax) / (by - ay)
            if px < x_cross:
                inside = not inside
    return inside


@nb.njit(cache=True, error_model="numpy")
def obstacle_force(
    px, py, vx, vy, radius, circles, edges, edge_owner, polyline_closed, a, b, c, d, k1, k2, mean
):
    """Summed (or, with ``mean``, averaged) force (N) of every static obstacle on an agent.

    Each circle and each polygon/segment contributes one force, from its closest
    boundary point (a polygon: the closest point over all its edges).
    """
    fx = 0.0
    fy = 0.0
    n_obstacles = circles.shape[0] + polyline_closed.shape[0]
    for k in range(circles.shape[0]):
        cx = circles[k, 0]
        cy = circles[k, 1]
        rad = circles[k, 2]
        dx = px - cx
        dy = py - cy
        dist = math.sqrt(dx * dx + dy * dy)
        if dist > COINCIDENT_EPS:
            wx = cx + rad * dx / dist
            wy = cy + rad * dy / dist
        else:
            wx = cx + rad
            wy = cy
        signed = dist - rad  # negative inside; _boundary_force then flips n outwards
        gx, gy = _boundary_force(px, py, vx, vy, wx, wy, signed, radius, a, b, c, d, k1, k2)
        fx += gx
        fy += gy
    e = 0
    n_edges = edges.shape[0]
    while e < n_edges:
        owner = edge_owner[e]
        start = e
        best_d2 = np.inf
        best_x = 0.0
        best_y = 0.0
        while e < n_edges and edge_owner[e] == owner:
            wx, wy, d2 = closest_point_on_segment(
                px, py, edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
            )
            if d2 < best_d2:
                best_d2 = d2
                best_x = wx
                best_y = wy
            e += 1
        signed = math.sqrt(best_d2)
        if polyline_closed[owner] and _inside_polygon(px, py, edges, start, e):
            signed = -signed
        gx, gy = _boundary_force(px, py, vx, vy, best_x, best_y, signed, radius, a, b, c, d, k1, k2)
        fx += gx
        fy += gy
    if mean and n_obstacles > 0:
        fx /= n_obstacles
        fy /= n_obstacles
    return fx, fy


@nb.njit(cache=True, inline="always", error_model="numpy")
def desired_velocity(px, py, gx, gy, v0, radius):
    """Goal-directed preferred velocity v0 * e_goal (m/s) and whether it is active.

    Inactive (zero desired force) when the agent is within its radius of the goal.
    """
    dx = gx - px
    dy = gy - py
    dist = math.sqrt(dx * dx + dy * dy)
    if dist < radius or dist <= COINCIDENT_EPS:
        return 0.0, 0.0, False
    return v0 * dx / dist, v0 * dy / dist, True


@nb.njit(cache=True, inline="always", error_model="numpy")
def wrap(angle):
    """Wrap an angle (rad) into [-pi, pi) (floor form: much cheaper than fmod)."""
    return angle - TWO_PI * math.floor((angle + math.pi) / TWO_PI)


@nb.njit(cache=True)
def pair_buffers(n_batch, n_agents, with_robot):
    """Scratch arrays for :func:`interaction_forces` (one row per evaluated pair)."""
    m = n_batch * (n_agents * (n_agents - 1) // 2 + (n_agents if with_robot else 0))
    return (
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
        np.empty(m),
    )


@nb.njit(cache=True, error_model="numpy")
def interaction_forces(
    pos,
    vel,
    radius,
    robot_pos,
    robot_vel,
    robot_radius,
    robot_seen,
    has_robot,
    a,
    b,
    c,
    d,
    k1,
    k2,
    buffers,
    out,
    b0,
    b1,
):
    """Pair forces (N) on every agent of crowds b0..b1-1, written into ``out`` [B,N,2].

    Each unordered human pair is evaluated once (f_ji = -f_ij exactly); with a robot, each
    human also gets the robot's pair force where ``robot_seen[b]`` (the robot itself is
    never pushed). All pairs of the chunk are laid out flat and evaluated in one long loop
    that LLVM vectorises; the sums are then accumulated in a fixed order (for agent i:
    pairs with j < i, then j > i, then the robot), so results are deterministic and
    independent of how crowds are batched.
    """
    n = pos.shape[1]
    dxs, dys, dvxs, dvys, rs, fxs, fys = buffers
    k = 0
    for bi in range(b0, b1):
        for i in range(n):
            pix = pos[bi, i, 0]
            piy = pos[bi, i, 1]
            vix = vel[bi, i, 0]
            viy = vel[bi, i, 1]
            ri = radius[bi, i]
            for j in range(i + 1, n):
                dxs[k] = pix - pos[bi, j, 0]
                dys[k] = piy - pos[bi, j, 1]
                dvxs[k] = vel[bi, j, 0] - vix
                dvys[k] = vel[bi, j, 1] - viy
                rs[k] = ri + radius[bi, j]
                k += 1
        if has_robot:
            for i in range(n):
                dxs[k] = pos[bi, i, 0] - robot_pos[bi, 0]
                dys[k] = pos[bi, i, 1] - robot_pos[bi, 1]
                dvxs[k] = robot_vel[bi, 0] - vel[bi, i, 0]
                dvys[k] = robot_vel[bi, 1] - vel[bi, i, 1]
                rs[k] = radius[bi, i] + robot_radius[bi]
                k += 1
    for q in range(k):
        dx = dxs[q]
        dy = dys[q]
        dist = math.sqrt(dx * dx + dy * dy)
        coincident = dist <= COINCIDENT_EPS
        safe = dist if not coincident else 1.0
        nx = dx / safe if not coincident else 1.0
        ny = dy / safe if not coincident else 0.0
        x = rs[q] - dist
        overlap = max(x, 0.0)
        dv_t = -dvxs[q] * ny + dvys[q] * nx
        radial = a * exp(x / b) + k1 * overlap
        tangential = c * exp(x / d) + k2 * overlap * dv_t
        fxs[q] = radial * nx - tangential * ny
        fys[q] = radial * ny + tangential * nx
    k = 0
    for bi in range(b0, b1):
        for i in range(n):
            out[bi, i, 0] = 0.0
            out[bi, i, 1] = 0.0
        for i in range(n):
            sx = 0.0
            sy = 0.0
            for j in range(i + 1, n):
                sx += fxs[k]
                sy += fys[k]
                out[bi, j, 0] -= fxs[k]
                out[bi, j, 1] -= fys[k]
                k += 1
            out[bi, i, 0] += sx
            out[bi, i, 1] += sy
        if has_robot:
            seen = robot_seen[bi]
            for i in range(n):
                if seen:
                    out[bi, i, 0] += fxs[k]
                    out[bi, i, 1] += fys[k]
                k += 1


@nb.njit(cache=True, error_model="numpy")
def add_obstacle_forces(
    pos,
    vel,
    radius,
    circles,
    edges,
    edge_owner,
    polyline_closed,
    a,
    b,
    c,
    d,
    k1,
    k2,
    obstacle_mean,
    out,
    b0,
    b1,
):
    """Add every static obstacle's force to ``out`` [B,N,2] for crowds b0..b1-1."""
    if circles.shape[0] + edges.shape[0] == 0:
        return
    for bi in range(b0, b1):
        for i in range(pos.shape[1]):
            ox, oy = obstacle_force(
                pos[bi, i, 0],
                pos[bi, i, 1],
                vel[bi, i, 0],
                vel[bi, i, 1],
                radius[bi, i],
                circles,
                edges,
                edge_owner,
                polyline_closed,
                a,
                b,
                c,
                d,
                k1,
                k2,
                obstacle_mean,
            )
            out[bi, i, 0] += ox
            out[bi, i, 1] += oy


@nb.njit(cache=True, error_model="numpy", inline="always")
def chunk_bounds(n_batch, n_chunks, chunk):
    """[b0, b1) crowds of chunk ``chunk`` when B crowds are split into ``n_chunks``."""
    size = (n_batch + n_chunks - 1) // n_chunks
    b0 = min(chunk * size, n_batch)
    return b0, min(b0 + size, n_batch)
