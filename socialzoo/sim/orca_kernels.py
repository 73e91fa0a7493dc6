"""Numba port of RVO2's per-agent ORCA step (float64, SI units).

One agent's new velocity, as ``RVO::Agent::computeNeighbors`` and
``computeNewVelocity`` compute it:

1. obstacle neighbours: the obstacle edges (tree vertices, see
   :mod:`socialzoo.sim.orca_obstacles`) whose outer side the agent is on, within
   ``time_horizon_obst * max_speed + radius``, sorted by distance (stable on ties, in the
   order the obstacle tree is visited);
2. agent neighbours: the ``max_neighbors`` closest other agents with squared distance
   below ``neighbor_dist**2``, by RVO2's insertion rule (exactly equal distances keep
   the candidate order, humans by index then the robot, where RVO2 keeps the order of
   its agent k-d tree: brute force finds the same set, the order only differs on exact
   ties);
3. obstacle half-planes (obstacle time horizon): the "already covered" test, collision
   with a vertex or the edge, oblique view, convex / non-convex vertices, foreign legs,
   projection on the cut-off circles / cut-off line / legs;
4. agent half-planes: truncated velocity-obstacle cone with the time horizon, or, when
   the discs already overlap, the cut-off circle of the time step; each agent takes half
   of the avoidance (line point = v + u/2);
5. the 2-D linear program from the preferred velocity over the max-speed disc, and the
   3-D fallback (obstacle lines hard) when it is infeasible.

Where RVO2 would divide by zero (an agent exactly on an obstacle vertex, two agents at
the same point with the same velocity, a velocity exactly on a cut-off centre) we pick a
fixed direction instead of producing NaN; RVO2 itself would return NaN there.

Precision: RVO2 computes in float32, this port in float64. From the same state both
give the same half-planes and, to float32 precision, the same velocity, except on
degenerate configurations that crowded ORCA produces by itself (an agent at max speed
with two half-planes through its current velocity, two discs pressed to exact contact):
there one rounding decides whether the 2-D program is feasible, and the two part by up
to centimetres per second (see ``tests/test_orca_vs_rvo2.py``).

Speed: :func:`solve_agents` handles a whole crowd per call, with the hot helpers
inlined; the environment kernel passes it :func:`unmanaged` views, since numba's atomic
reference counting of array arguments would otherwise cost more than the arithmetic.
The obstacle helpers stay separate functions (shorter compilation) and are skipped
when there are no obstacles.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from socialzoo.sim.orca_lp import RVO_EPSILON, linear_program2, linear_program3

#: Squared lengths below this (m^2 or (m/s)^2) count as zero in the NaN guards.
TINY_SQ = 1e-300


@nb.njit(cache=True, error_model="numpy")
def obstacle_neighbors(px, py, range_sq, geom, link, tree, stack, out_idx, out_dist):
    """Obstacle vertices (edges) near (px, py), closest first; returns their count.

    Visits the obstacle tree in RVO2's order (near side, the node, far side when the
    splitting line is within range), keeping the edges the agent is on the right
    (outer) side of whose squared segment distance is below ``range_sq`` (m^2).
    """
    if tree.shape[0] == 0:
        return 0
    count = 0
    stack[0, 0] = 0
    stack[0, 1] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top, 0]
        phase = stack[top, 1]
        o1 = tree[node, 0]
        o2 = link[o1, 0]
        ax = geom[o1, 0]
        ay = geom[o1, 1]
        bx = geom[o2, 0]
        by = geom[o2, 1]
        left_of = (ax - px) * (by - ay) - (ay - py) * (bx - ax)
        if phase == 0:
            stack[top, 0] = node
            stack[top, 1] = 1
            top += 1
            near = tree[node, 1] if left_of >= 0.0 else tree[node, 2]
            if near >= 0:
                stack[top, 0] = near
                stack[top, 1] = 0
                top += 1
            continue
        ex = bx - ax
        ey = by - ay
        edge_sq = ex * ex + ey * ey
        if left_of * left_of / edge_sq < range_sq:
            if left_of < 0.0:
                r = ((px - ax) * ex + (py - ay) * ey) / edge_sq
                if r < 0.0:
                    dx = px - ax
                    dy = py - ay
                elif r > 1.0:
                    dx = px - bx
                    dy = py - by
                else:
                    dx = px - (ax + r * ex)
                    dy = py - (ay + r * ey)
                dist_sq = dx * dx + dy * dy
                if dist_sq < range_sq:
                    k = count
                    count += 1
                    while k != 0 and dist_sq < out_dist[k - 1]:
                        out_dist[k] = out_dist[k - 1]
                        out_idx[k] = out_idx[k - 1]
                        k -= 1
                    out_dist[k] = dist_sq
                    out_idx[k] = o1
            far = tree[node, 2] if left_of >= 0.0 else tree[node, 1]
            if far >= 0:
                stack[top, 0] = far
                stack[top, 1] = 0
                top += 1
    return count


@nb.njit(cache=True, error_model="numpy", inline="always")
def agent_neighbors(self_idx, px, py, cand_pos, n_cand, range_sq, max_neighbors, out_idx, out_dist):
    """The ``max_neighbors`` closest candidates (rows of ``cand_pos``) within range.

    RVO2's insertion: a candidate enters when its squared distance is below the
    current range, which shrinks to the farthest kept one once the list is full.
    ``self_idx`` (-1 for none) is skipped. Returns the count.
    """
    if max_neighbors <= 0:
        return 0
    count = 0
    for j in range(n_cand):
        if j == self_idx:
            continue
        dx = px - cand_pos[j, 0]
        dy = py - cand_pos[j, 1]
        dist_sq = dx * dx + dy * dy
        if dist_sq < range_sq:
            if count < max_neighbors:
                count += 1
            k = count - 1
            while k != 0 and dist_sq < out_dist[k - 1]:
                out_dist[k] = out_dist[k - 1]
                out_idx[k] = out_idx[k - 1]
                k -= 1
            out_dist[k] = dist_sq
            out_idx[k] = j
            if count == max_neighbors:
                range_sq = out_dist[count - 1]
    return count


@nb.njit(cache=True, error_model="numpy", inline="always")
def _push_line(lines, n, px, py, dx, dy):
    lines[n, 0] = px
    lines[n, 1] = py
    lines[n, 2] = dx
    lines[n, 3] = dy
    return n + 1


@nb.njit(cache=True, error_model="numpy")
def obstacle_lines(px, py, vx, vy, radius, inv_tau_obst, geom, link, ob_idx, n_ob, lines):
    """Obstacle half-planes of one agent into ``lines[0:]``; returns their count."""
    n = 0
    radius_sq = radius * radius
    for k in range(n_ob):
        o1 = ob_idx[k]
        o2 = link[o1, 0]
        r1x = geom[o1, 0] - px
        r1y = geom[o1, 1] - py
        r2x = geom[o2, 0] - px
        r2y = geom[o2, 1] - py

        covered = False
        for j in range(n):
            lpx = lines[j, 0]
            lpy = lines[j, 1]
            ldx = lines[j, 2]
            ldy = lines[j, 3]
            d1 = (inv_tau_obst * r1x - lpx) * ldy - (inv_tau_obst * r1y - lpy) * ldx
            d2 = (inv_tau_obst * r2x - lpx) * ldy - (inv_tau_obst * r2y - lpy) * ldx
            if (
                d1 - inv_tau_obst * radius >= -RVO_EPSILON
                and d2 - inv_tau_obst * radius >= -RVO_EPSILON
            ):
                covered = True
                break
        if covered:
            continue

        dist_sq1 = r1x * r1x + r1y * r1y
        dist_sq2 = r2x * r2x + r2y * r2y
        ovx = geom[o2, 0] - geom[o1, 0]
        ovy = geom[o2, 1] - geom[o1, 1]
        s = (-r1x * ovx - r1y * ovy) / (ovx * ovx + ovy * ovy)
        lx = -r1x - s * ovx
        ly = -r1y - s * ovy
        dist_sq_line = lx * lx + ly * ly

        if s < 0.0 and dist_sq1 <= radius_sq:
            # Collision with the left vertex (ignored when it is not convex).
            if link[o1, 2]:
                nx, ny = -r1y, r1x
                if dist_sq1 > TINY_SQ:
                    inv = 1.0 / math.sqrt(dist_sq1)
                    n = _push_line(lines, n, 0.0, 0.0, nx * inv, ny * inv)
                else:  # agent centre on the vertex: the edge's outward normal
                    n = _push_line(lines, n, 0.0, 0.0, -geom[o1, 2], -geom[o1, 3])
            continue
        if s > 1.0 and dist_sq2 <= radius_sq:
            # Collision with the right vertex (left to the next edge unless that misses).
            if link[o2, 2] and r2x * geom[o2, 3] - r2y * geom[o2, 2] >= 0.0:
                nx, ny = -r2y, r2x
                if dist_sq2 > TINY_SQ:
                    inv = 1.0 / math.sqrt(dist_sq2)
                    n = _push_line(lines, n, 0.0, 0.0, nx * inv, ny * inv)
                else:
                    n = _push_line(lines, n, 0.0, 0.0, -geom[o1, 2], -geom[o1, 3])
            continue
        if s >= 0.0 and s <= 1.0 and dist_sq_line <= radius_sq:
            # Collision with the edge itself.
            n = _push_line(lines, n, 0.0, 0.0, -geom[o1, 2], -geom[o1, 3])
            continue

        # No collision: the legs of the velocity obstacle.
        same = False  # obliquely viewed: both legs from one vertex
        if s < 0.0 and dist_sq_line <= radius_sq:
            if not link[o1, 2]:
                continue
            o2 = o1
            r2x, r2y, dist_sq2 = r1x, r1y, dist_sq1
            same = True
            leg = math.sqrt(dist_sq1 - radius_sq)
            inv = 1.0 / dist_sq1
            llx = (r1x * leg - r1y * radius) * inv
            lly = (r1x * radius + r1y * leg) * inv
            rlx = (r1x * leg + r1y * radius) * inv
            rly = (-r1x * radius + r1y * leg) * inv
        elif s > 1.0 and dist_sq_line <= radius_sq:
            if not link[o2, 2]:
                continue
            o1 = o2
            r1x, r1y, dist_sq1 = r2x, r2y, dist_sq2
            same = True
            leg = math.sqrt(dist_sq2 - radius_sq)
            inv = 1.0 / dist_sq2
            llx = (r2x * leg - r2y * radius) * inv
            lly = (r2x * radius + r2y * leg) * inv
            rlx = (r2x * leg + r2y * radius) * inv
            rly = (-r2x * radius + r2y * leg) * inv
        else:
            if link[o1, 2]:
                leg = math.sqrt(dist_sq1 - radius_sq)
                inv = 1.0 / dist_sq1
                llx = (r1x * leg - r1y * radius) * inv
                lly = (r1x * radius + r1y * leg) * inv
            else:  # non-convex left vertex: the left leg extends the cut-off line
                llx = -geom[o1, 2]
                lly = -geom[o1, 3]
            if link[o2, 2]:
                leg = math.sqrt(dist_sq2 - radius_sq)
                inv = 1.0 / dist_sq2
                rlx = (r2x * leg + r2y * radius) * inv
                rly = (-r2x * radius + r2y * leg) * inv
            else:
                rlx = geom[o1, 2]
                rly = geom[o1, 3]

        # A leg pointing into the neighbouring edge is replaced by that edge
        # ("foreign" leg: projecting on it adds no constraint).
        left_nb = link[o1, 1]
        left_foreign = False
        right_foreign = False
        if link[o1, 2] and llx * (-geom[left_nb, 3]) - lly * (-geom[left_nb, 2]) >= 0.0:
            llx = -geom[left_nb, 2]
            lly = -geom[left_nb, 3]
            left_foreign = True
        if link[o2, 2] and rlx * geom[o2, 3] - rly * geom[o2, 2] <= 0.0:
            rlx = geom[o2, 2]
            rly = geom[o2, 3]
            right_foreign = True

        lcx = inv_tau_obst * r1x
        lcy = inv_tau_obst * r1y
        rcx = inv_tau_obst * r2x
        rcy = inv_tau_obst * r2y
        cvx = rcx - lcx
        cvy = rcy - lcy
        wlx = vx - lcx
        wly = vy - lcy
        if same:
            t = 0.5
        else:
            t = (wlx * cvx + wly * cvy) / (cvx * cvx + cvy * cvy)
        t_left = wlx * llx + wly * lly
        wrx = vx - rcx
        wry = vy - rcy
        t_right = wrx * rlx + wry * rly
        cut_r = radius * inv_tau_obst

        if (t < 0.0 and t_left < 0.0) or (same and t_left < 0.0 and t_right < 0.0):
            # Project on the left cut-off circle.
            norm_sq = wlx * wlx + wly * wly
            if norm_sq > TINY_SQ:
                inv = 1.0 / math.sqrt(norm_sq)
                ux = wlx * inv
                uy = wly * inv
            else:
                ux = -r1x / math.sqrt(dist_sq1)
                uy = -r1y / math.sqrt(dist_sq1)
            n = _push_line(lines, n, lcx + cut_r * ux, lcy + cut_r * uy, uy, -ux)
            continue
        if t > 1.0 and t_right < 0.0:
            # Project on the right cut-off circle.
            norm_sq = wrx * wrx + wry * wry
            if norm_sq > TINY_SQ:
                inv = 1.0 / math.sqrt(norm_sq)
                ux = wrx * inv
                uy = wry * inv
            else:
                ux = -r2x / math.sqrt(dist_sq2)
                uy = -r2y / math.sqrt(dist_sq2)
            n = _push_line(lines, n, rcx + cut_r * ux, rcy + cut_r * uy, uy, -ux)
            continue

        # Project on the cut-off line, the left leg or the right leg, whichever is closest.
        inf = math.inf
        if t < 0.0 or t > 1.0 or same:
            dsq_cut = inf
        else:
            ex = vx - (lcx + t * cvx)
            ey = vy - (lcy + t * cvy)
            dsq_cut = ex * ex + ey * ey
        if t_left < 0.0:
            dsq_left = inf
        else:
            ex = vx - (lcx + t_left * llx)
            ey = vy - (lcy + t_left * lly)
            dsq_left = ex * ex + ey * ey
        if t_right < 0.0:
            dsq_right = inf
        else:
            ex = vx - (rcx + t_right * rlx)
            ey = vy - (rcy + t_right * rly)
            dsq_right = ex * ex + ey * ey

        if dsq_cut <= dsq_left and dsq_cut <= dsq_right:
            dx = -geom[o1, 2]
            dy = -geom[o1, 3]
            n = _push_line(lines, n, lcx + cut_r * (-dy), lcy + cut_r * dx, dx, dy)
            continue
        if dsq_left <= dsq_right:
            if left_foreign:
                continue
            n = _push_line(lines, n, lcx + cut_r * (-lly), lcy + cut_r * llx, llx, lly)
            continue
        if right_foreign:
            continue
        dx = -rlx
        dy = -rly
        n = _push_line(lines, n, rcx + cut_r * (-dy), rcy + cut_r * dx, dx, dy)
    return n


@nb.njit(cache=True, error_model="numpy", inline="always")
def agent_lines(
    self_idx,
    px,
    py,
    vx,
    vy,
    radius,
    inv_tau,
    inv_dt,
    cand_pos,
    cand_vel,
    cand_rad,
    nb_idx,
    n_nb,
    lines,
    start,
):
    """Agent half-planes of one agent into ``lines[start:]``; returns the new count."""
    n = start
    for k in range(n_nb):
        j = nb_idx[k]
        rpx = cand_pos[j, 0] - px
        rpy = cand_pos[j, 1] - py
        rvx = vx - cand_vel[j, 0]
        rvy = vy - cand_vel[j, 1]
        dist_sq = rpx * rpx + rpy * rpy
        comb = radius + cand_rad[j]
        comb_sq = comb * comb
        if dist_sq > comb_sq:
            wx = rvx - inv_tau * rpx
            wy = rvy - inv_tau * rpy
            w_sq = wx * wx + wy * wy
            dot = wx * rpx + wy * rpy
            if dot < 0.0 and dot * dot > comb_sq * w_sq:
                # Project on the cut-off circle.
                w_len = math.sqrt(w_sq)
                inv = 1.0 / w_len
                ux = wx * inv
                uy = wy * inv
                dx = uy
                dy = -ux
                scale = comb * inv_tau - w_len
                uvx = scale * ux
                uvy = scale * uy
            else:
                # Project on the legs.
                leg = math.sqrt(dist_sq - comb_sq)
                inv = 1.0 / dist_sq
                if rpx * wy - rpy * wx > 0.0:
                    dx = (rpx * leg - rpy * comb) * inv
                    dy = (rpx * comb + rpy * leg) * inv
                else:
                    dx = -((rpx * leg + rpy * comb) * inv)
                    dy = -((-rpx * comb + rpy * leg) * inv)
                proj = rvx * dx + rvy * dy
                uvx = proj * dx - rvx
                uvy = proj * dy - rvy
        else:
            # Already overlapping: cut-off circle of one time step.
            wx = rvx - inv_dt * rpx
            wy = rvy - inv_dt * rpy
            w_len = math.sqrt(wx * wx + wy * wy)
            if w_len * w_len > TINY_SQ:
                inv = 1.0 / w_len
                ux = wx * inv
                uy = wy * inv
            else:  # same point, same velocity: separate along x by index order
                ux = 1.0 if self_idx < j else -1.0
                uy = 0.0
            dx = uy
            dy = -ux
            scale = comb * inv_dt - w_len
            uvx = scale * ux
            uvy = scale * uy
        n = _push_line(lines, n, vx + 0.5 * uvx, vy + 0.5 * uvy, dx, dy)
    return n


@nb.njit(cache=True, error_model="numpy", inline="always")
def agent_new_velocity(
    self_idx,
    px,
    py,
    vx,
    vy,
    radius,
    max_speed,
    pref_x,
    pref_y,
    cand_pos,
    cand_vel,
    cand_rad,
    n_cand,
    neighbor_dist_sq,
    max_neighbors,
    geom,
    link,
    tree,
    inv_tau,
    inv_tau_obst,
    tau_obst,
    inv_dt,
    nb_idx,
    nb_dist,
    ob_idx,
    ob_dist,
    stack,
    lines,
    proj,
):
    """ORCA velocity of one agent (m/s), RVO2's computeNeighbors + computeNewVelocity.

    Args:
        self_idx: the agent's row in the candidate arrays (-1 when not among them).
        px, py, vx, vy: its position (m) and current velocity (m/s).
        radius: its (inflated) radius (m).  max_speed: m/s.  pref_x, pref_y: m/s.
        cand_pos, cand_vel, cand_rad: [>= n_cand, ...] possible agent neighbours.
        n_cand: candidates in use.
        neighbor_dist_sq: squared neighbour distance (m^2).  max_neighbors: count.
        geom, link, tree: :class:`~socialzoo.sim.orca_obstacles.OrcaObstacles` arrays.
        inv_tau, inv_tau_obst: 1 / time horizons (1/s).  tau_obst: s.
        inv_dt: 1 / time step (1/s), the horizon of overlapping pairs.
        nb_idx, nb_dist, ob_idx, ob_dist, stack, lines, proj: scratch buffers.

    Returns:
        (vx', vy', n_lines, n_obstacle_lines, fail): the new velocity, the half-planes
        written to ``lines`` and the index of the line the 2-D program failed on
        (``n_lines`` when it was feasible).
    """
    n_obst = 0
    if tree.shape[0] > 0:
        rng = tau_obst * max_speed + radius
        n_ob = obstacle_neighbors(px, py, rng * rng, geom, link, tree, stack, ob_idx, ob_dist)
        n_obst = obstacle_lines(
            px, py, vx, vy, radius, inv_tau_obst, geom, link, ob_idx, n_ob, lines
        )
    n_nb = agent_neighbors(
        self_idx, px, py, cand_pos, n_cand, neighbor_dist_sq, max_neighbors, nb_idx, nb_dist
    )
    n_lines = agent_lines(
        self_idx,
        px,
        py,
        vx,
        vy,
        radius,
        inv_tau,
        inv_dt,
        cand_pos,
        cand_vel,
        cand_rad,
        nb_idx,
        n_nb,
        lines,
        n_obst,
    )
    fail, nvx, nvy = linear_program2(lines, n_lines, max_speed, pref_x, pref_y, False)
    if fail < n_lines:
        nvx, nvy = linear_program3(lines, n_lines, n_obst, fail, max_speed, nvx, nvy, proj)
    return nvx, nvy, n_lines, n_obst, fail


@nb.njit(cache=True, error_model="numpy")
def solve_agents(
    starts,
    n_solve,
    cand_pos,
    cand_vel,
    cand_rad,
    pref,
    max_speed,
    neighbor_dist_sq,
    max_neighbors,
    geom,
    link,
    tree,
    inv_tau,
    inv_tau_obst,
    tau_obst,
    inv_dt,
    nb_idx,
    nb_dist,
    ob_idx,
    ob_dist,
    stack,
    lines,
    proj,
    out,
    lines_out,
    info_out,
):
    """New velocities (m/s) of the agents of independent problems (crowds).

    Problem k owns the candidate rows ``starts[k]`` .. ``starts[k + 1] - 1`` (positions m,
    velocities m/s, inflated radii m); its first ``n_solve[k]`` rows are the agents to
    solve, each against all the problem's other rows, with ``pref`` [rows, 2] and
    ``max_speed`` [rows] theirs. Writes ``out`` [rows, 2]. When ``info_out`` [K, 3] is
    not empty, it gets (n_lines, n_obstacle_lines, fail) of each problem's last agent and
    ``lines_out`` [K, L, 4] its half-planes.

    The environment kernel calls this once per crowd and substep with unmanaged views
    (:func:`unmanaged`); :func:`socialzoo.sim.orca.orca_velocity` calls it from Python
    with all its problems at once (so that no other entry point needs compiling).
    """
    for k in range(starts.shape[0] - 1):
        s0 = starts[k]
        s1 = starts[k + 1]
        cp = cand_pos[s0:s1]
        cv = cand_vel[s0:s1]
        cr = cand_rad[s0:s1]
        n_lines = 0
        n_obst = 0
        fail = 0
        for i in range(n_solve[k]):
            row = s0 + i
            nvx, nvy, n_lines, n_obst, fail = agent_new_velocity(
                i,
                cp[i, 0],
                cp[i, 1],
                cv[i, 0],
                cv[i, 1],
                cr[i],
                max_speed[row],
                pref[row, 0],
                pref[row, 1],
                cp,
                cv,
                cr,
                s1 - s0,
                neighbor_dist_sq,
                max_neighbors,
                geom,
                link,
                tree,
                inv_tau,
                inv_tau_obst,
                tau_obst,
                inv_dt,
                nb_idx,
                nb_dist,
                ob_idx,
                ob_dist,
                stack,
                lines,
                proj,
            )
            out[row, 0] = nvx
            out[row, 1] = nvy
        if info_out.shape[0] > 0:
            info_out[k, 0] = n_lines
            info_out[k, 1] = n_obst
            info_out[k, 2] = fail
            lines_out[k, :n_lines] = lines[:n_lines]


@intrinsic
def _voidptr(typingctx, address):
    """An integer address as a void pointer (for :func:`numba.carray`)."""
    sig = types.voidptr(address)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return sig, codegen


@nb.njit(cache=True, inline="always")
def unmanaged(arr):
    """A view of C-contiguous ``arr`` without a reference count.

    Numba atomically increments and decrements the reference count of every array it
    passes to (or binds in) a function; ORCA's per-agent step handles about twenty
    arrays, and those atomics cost more than its arithmetic. Views made here skip them.
    The caller must keep ``arr`` itself alive while the view is in use.
    """
    return nb.carray(_voidptr(arr.ctypes.data), arr.shape, arr.dtype)


@nb.njit(cache=True)
def workspace(n_cand, max_neighbors, n_vertices):
    """Owner buffers (float64, int64) of one agent solver (see :func:`workspace_views`)."""
    k = max(max_neighbors, 1)
    v = max(n_vertices, 1)
    n_lines = n_vertices + max(max_neighbors, 0) + 1
    n_float = 10 * n_cand + k + v + 8 * n_lines
    n_int = k + v + 2 * (2 * v + 2) + 3
    return np.zeros(n_float), np.zeros(n_int, np.int64)


@nb.njit(cache=True, inline="always")
def workspace_views(fbuf, ibuf, n_cand, max_neighbors, n_vertices):
    """Unmanaged views into the :func:`workspace` buffers (keep those alive).

    Returns (cand_pos [M, 2], cand_vel [M, 2], cand_rad [M], pref [M, 2], max_speed [M],
    new_vel [M, 2], nb_idx [k], nb_dist [k], ob_idx [V], ob_dist [V], stack [2V + 2, 2],
    lines [L, 4], proj [L, 4], starts [2], n_solve [1]).
    """
    k = max(max_neighbors, 1)
    v = max(n_vertices, 1)
    n_lines = n_vertices + max(max_neighbors, 0) + 1
    m = n_cand
    f = unmanaged(fbuf)
    i = unmanaged(ibuf)
    a = 2 * m
    b = a + 2 * m
    c = b + m
    d = c + k
    e = d + v
    g = e + 4 * n_lines
    h = g + 4 * n_lines
    q = h + 5 * m
    cand_pos = f[0:a].reshape((m, 2))
    cand_vel = f[a:b].reshape((m, 2))
    cand_rad = f[b:c]
    pref = f[h : h + 2 * m].reshape((m, 2))
    max_speed = f[h + 2 * m : h + 3 * m]
    new_vel = f[h + 3 * m : q].reshape((m, 2))
    nb_dist = f[c:d]
    ob_dist = f[d:e]
    lines = f[e:g].reshape((n_lines, 4))
    proj = f[g:h].reshape((n_lines, 4))
    nb_idx = i[0:k]
    ob_idx = i[k : k + v]
    w = k + v + 2 * (2 * v + 2)
    stack = i[k + v : w].reshape((2 * v + 2, 2))
    starts = i[w : w + 2]
    n_solve = i[w + 2 : w + 3]
    return (
        cand_pos,
        cand_vel,
        cand_rad,
        pref,
        max_speed,
        new_vel,
        nb_idx,
        nb_dist,
        ob_idx,
        ob_dist,
        stack,
        lines,
        proj,
        starts,
        n_solve,
    )


@nb.njit(cache=True)
def keep_alive(fbuf, ibuf):
    """A last use of the workspace owners: they outlive their unmanaged views."""
    return fbuf.shape[0] + ibuf.shape[0]


@nb.njit(cache=True, error_model="numpy", inline="always")
def scripted_pref_velocity(px, py, gx, gy, v_max, scale_by_v_max):
    """Reference preferred velocity: unit vector to the goal, or the raw offset (m/s)
    when closer than 1 m; times ``v_max`` when ``scale_by_v_max``."""
    dx = gx - px
    dy = gy - py
    dist = math.sqrt(dx * dx + dy * dy)
    if dist > 1.0:
        dx /= dist
        dy /= dist
    if scale_by_v_max:
        dx *= v_max
        dy *= v_max
    return dx, dy


def scripted_pref_velocity_np(position, goal, v_max, scale_by_v_max: bool) -> np.ndarray:
    """Vectorised :func:`scripted_pref_velocity`: arrays [..., 2] (m, m/s), v_max [...]."""
    offset = goal - position
    dist = np.sqrt(offset[..., 0] * offset[..., 0] + offset[..., 1] * offset[..., 1])
    far = dist > 1.0
    pref = np.where(far[..., None], offset / np.where(far, dist, 1.0)[..., None], offset)
    if scale_by_v_max:
        pref = pref * v_max[..., None]
    return pref


def solver_scratch(n_cand: int, max_neighbors: int, n_vertices: int) -> tuple:
    """Plain NumPy scratch arrays for :func:`solve_agents` called from Python:
    (nb_idx, nb_dist, ob_idx, ob_dist, stack, lines, proj)."""
    k = max(max_neighbors, 1)
    v = max(n_vertices, 1)
    n_lines = n_vertices + max(max_neighbors, 0) + 1
    return (
        np.zeros(k, np.int64),
        np.zeros(k),
        np.zeros(v, np.int64),
        np.zeros(v),
        np.zeros((2 * v + 2, 2), np.int64),
        np.zeros((n_lines, 4)),
        np.zeros((n_lines, 4)),
    )
