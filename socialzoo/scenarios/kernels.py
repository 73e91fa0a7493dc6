"""The per-step scenario rules (goal lists, PT respawns) as numba kernels.

They run after every robot step in which a human is near its goal; with small numpy
calls per human they cost tens of µs, here a few. Each kernel reproduces its numpy
definition bit for bit (``tests/test_env_fast_paths.py`` compares them). Units: m.
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, error_model="numpy")
def rotate_goal_lists(position, goal, goals, radius, static, arrived):
    """Set ``arrived`` [N] to the non-static humans within ``radius`` [N] (m) of their
    current ``goal`` [N, 2] (m) and, when the lists ``goals`` [N, K, 2] hold K > 1 goals,
    move each arrived human's current goal to the end of its list (in place)."""
    k = goals.shape[1]
    for i in range(position.shape[0]):
        hit = (math.hypot(position[i, 0] - goal[i, 0], position[i, 1] - goal[i, 1])
               <= radius[i]) and not static[i]
        arrived[i] = hit
        if hit and k > 1:
            gx, gy = goals[i, 0, 0], goals[i, 0, 1]
            for j in range(k - 1):
                goals[i, j, 0] = goals[i, j + 1, 0]
                goals[i, j, 1] = goals[i, j + 1, 1]
            goals[i, k - 1, 0] = gx
            goals[i, k - 1, 1] = gy
            goal[i, 0] = goals[i, 0, 0]
            goal[i, 1] = goals[i, 0, 1]


@nb.njit(cache=True, error_model="numpy")
def _max_except(values, skip):
    """Largest of ``values`` [N] leaving out index ``skip`` (-1: none); NaN if one is NaN
    (as ``ndarray.max``), -inf if none is left."""
    best = -math.inf
    nan = False
    for j in range(values.shape[0]):
        if j != skip:
            v = values[j]
            if v != v:
                nan = True
            elif v > best:
                best = v
    return math.nan if nan else best


@nb.njit(cache=True, error_model="numpy")
def respawn_lane(position, velocity, goal, goals, radius, respawned, robot_radius, trigger,
                 respawn_x, goal_x, half_height):
    """The PT respawn rule, in place: every human within ``trigger`` (m) of its ``goal``
    [N, 2], in index order, moves to x = max(``respawn_x``, x_rear + 2 r_max) (x_rear: the
    rearmost other human's x, after earlier respawns; r_max: the largest of ``radius``
    [N] and ``robot_radius``, m) at its y clipped to
    [-``half_height``, ``half_height``]; its goal and every entry of its list ``goals``
    [N, K, 2] become (``goal_x``, y) and its row of ``velocity`` [N, 2] (or [0, 2]: none)
    is zeroed. Sets ``respawned`` [N]."""
    n = position.shape[0]
    r_max = _max_except(radius, -1)  # then Python's max(r_max, robot_radius)
    spacing = 2.0 * (robot_radius if robot_radius > r_max else r_max)
    for i in range(n):
        dx = position[i, 0] - goal[i, 0]
        dy = position[i, 1] - goal[i, 1]
        respawned[i] = math.sqrt(dx * dx + dy * dy) <= trigger
    for i in range(n):
        if not respawned[i]:
            continue
        x = respawn_x
        if n > 1:
            ahead = _max_except(position[:, 0], i) + spacing
            if ahead > x:
                x = ahead
        y = position[i, 1]
        if y < -half_height:
            y = -half_height
        elif y > half_height:
            y = half_height
        position[i, 0] = x
        position[i, 1] = y
        if velocity.shape[0]:
            velocity[i, 0] = 0.0
            velocity[i, 1] = 0.0
        for j in range(goals.shape[1]):
            goals[i, j, 0] = goal_x
            goals[i, j, 1] = y
        goal[i, 0] = goal_x
        goal[i, 1] = y
