"""Bookkeeping shared by every model kernel at the end of a substep (numba)."""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True)
def finish_substep(b, s, pos, vel, heading, omega, robot_pos, robot_vel, robot_radius, radius,
                   dt, has_robot, min_robot_dist, rec_pos, rec_vel, rec_heading, rec_omega):
    """Move the robot (p += u dt), track the robot-human surface distance, record.

    ``pos`` etc. are the arrays of crowd ``b`` after substep ``s``; ``min_robot_dist[b]``
    keeps the smallest surface distance (m, negative when overlapping) seen so far.
    """
    if has_robot:
        robot_pos[0] += robot_vel[0] * dt
        robot_pos[1] += robot_vel[1] * dt
        best = min_robot_dist[b]
        for i in range(pos.shape[0]):
            dx = pos[i, 0] - robot_pos[0]
            dy = pos[i, 1] - robot_pos[1]
            gap = math.sqrt(dx * dx + dy * dy) - radius[i] - robot_radius
            if gap < best:
                best = gap
        min_robot_dist[b] = best
    if rec_pos.shape[0] > 0:
        for i in range(pos.shape[0]):
            rec_pos[s, b, i, 0] = pos[i, 0]
            rec_pos[s, b, i, 1] = pos[i, 1]
            rec_vel[s, b, i, 0] = vel[i, 0]
            rec_vel[s, b, i, 1] = vel[i, 1]
            rec_heading[s, b, i] = heading[i]
            rec_omega[s, b, i] = omega[i]
