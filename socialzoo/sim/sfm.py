"""Social Force Model (Helbing et al. 2000, with Guo's tangential term).

State per agent: position p and velocity v (m, m/s). Each substep of length dt (s),
from the state at the start of the substep (all agents simultaneously):

    F   = m (v_d - v) / tau  +  sum_j f_ij  +  f_robot (if visible)  +  F_obstacles
    p  += v dt               (old velocity, explicit Euler as the reference software)
    v  += F / m dt
    |v| <= v0                 (speed clipped to the preferred speed)

v_d = v0 * e_goal for scripted agents (zero desired force within the agent's radius of
its goal) or the externally given preferred velocity. The heading reported for SFM
agents is the velocity angle (kept when the agent stands still) and the angular
velocity its wrapped change over the last substep (when recording every substep) or
over the whole call (e.g. one 0.25 s robot step).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from socialzoo.sim.forces import (
    add_obstacle_forces,
    chunk_bounds,
    desired_velocity,
    interaction_forces,
    pair_buffers,
    wrap,
)
from socialzoo.sim.substep import finish_substeps

#: Reference-software defaults (SI units); each can be overridden via ``params``.
SFM_DEFAULTS: dict[str, float | str] = {
    "mass": 75.0,  # kg
    "tau": 0.5,  # s, relaxation time
    "A": 2000.0,  # N
    "B": 0.08,  # m
    "C": 120.0,  # N
    "D": 0.6,  # m
    "k1": 1.2e5,  # kg/s^2, body compression
    "k2": 2.4e5,  # kg/(m s), sliding friction
    "obstacle_force": "sum",  # "sum" (reference plain path) or "mean" (its numba path)
}

SFM_CHOICES: dict[str, tuple[str, ...]] = {"obstacle_force": ("sum", "mean")}


@nb.njit(cache=True)
def velocity_heading(vx, vy, old_heading):
    """Velocity angle (rad), or the old heading when the agent stands still."""
    if vx * vx + vy * vy > 1e-24:
        return math.atan2(vy, vx)
    return old_heading


@nb.njit(cache=True, error_model="numpy")
def update_velocity_heading(vel, heading, omega, elapsed, b0, b1):
    """Set heading to the velocity angle and omega to its wrapped change over ``elapsed`` s."""
    for bi in range(b0, b1):
        for i in range(vel.shape[1]):
            new_heading = velocity_heading(vel[bi, i, 0], vel[bi, i, 1], heading[bi, i])
            omega[bi, i] = wrap(new_heading - heading[bi, i]) / elapsed
            heading[bi, i] = new_heading


@nb.njit(cache=True, error_model="numpy")
def _sfm_chunk(
    b0,
    b1,
    pos,
    vel,
    heading,
    omega,
    goal,
    radius,
    v_max,
    pref_vel,
    pref_given,
    robot_pos,
    robot_vel,
    robot_radius,
    robot_visible,
    has_robot,
    circles,
    edges,
    edge_owner,
    polyline_closed,
    n_substeps,
    dt,
    mass,
    tau,
    a,
    b,
    c,
    d,
    k1,
    k2,
    obstacle_mean,
    min_robot_dist,
    rec_pos,
    rec_vel,
    rec_heading,
    rec_omega,
):
    """Advance crowds b0..b1-1 by ``n_substeps`` SFM substeps in place."""
    n = pos.shape[1]
    force = np.empty((pos.shape[0], n, 2))
    buffers = pair_buffers(b1 - b0, n, has_robot)
    recording = rec_pos.shape[0] > 0
    for s in range(n_substeps):
        interaction_forces(
            pos,
            vel,
            radius,
            robot_pos,
            robot_vel,
            robot_radius,
            robot_visible,
            has_robot,
            a,
            b,
            c,
            d,
            k1,
            k2,
            buffers,
            force,
            b0,
            b1,
        )
        add_obstacle_forces(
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
            force,
            b0,
            b1,
        )
        for bi in range(b0, b1):
            for i in range(n):
                # written out, not a helper taking the arrays: passing arrays to an inlined
                # function costs reference counting per call and halves the kernel's speed
                if pref_given[bi, i]:
                    vdx = pref_vel[bi, i, 0]
                    vdy = pref_vel[bi, i, 1]
                    active = True
                else:
                    vdx, vdy, active = desired_velocity(
                        pos[bi, i, 0],
                        pos[bi, i, 1],
                        goal[bi, i, 0],
                        goal[bi, i, 1],
                        v_max[bi, i],
                        radius[bi, i],
                    )
                vx = vel[bi, i, 0]
                vy = vel[bi, i, 1]
                fx = force[bi, i, 0]
                fy = force[bi, i, 1]
                if active:
                    fx += mass * (vdx - vx) / tau
                    fy += mass * (vdy - vy) / tau
                pos[bi, i, 0] += vx * dt
                pos[bi, i, 1] += vy * dt
                nvx = vx + fx / mass * dt
                nvy = vy + fy / mass * dt
                speed = math.sqrt(nvx * nvx + nvy * nvy)
                vmax = v_max[bi, i]
                if speed > vmax:
                    scale = vmax / speed
                    nvx *= scale
                    nvy *= scale
                vel[bi, i, 0] = nvx
                vel[bi, i, 1] = nvy
        if recording:
            update_velocity_heading(vel, heading, omega, dt, b0, b1)
        finish_substeps(
            s,
            b0,
            b1,
            pos,
            vel,
            heading,
            omega,
            robot_pos,
            robot_vel,
            robot_radius,
            radius,
            dt,
            has_robot,
            min_robot_dist,
            rec_pos,
            rec_vel,
            rec_heading,
            rec_omega,
        )
    if not recording and n_substeps > 0:
        update_velocity_heading(vel, heading, omega, n_substeps * dt, b0, b1)


@nb.njit(cache=True)
def sfm_advance(n_chunks, *args):
    """Advance B crowds (arrays [B, N, ...]) by SFM substeps in place, serially."""
    _sfm_chunk(0, args[0].shape[0], *args)


@nb.njit(cache=True, parallel=True)
def sfm_advance_parallel(n_chunks, *args):
    """As :func:`sfm_advance`, with the crowds split into ``n_chunks`` parallel chunks."""
    n_batch = args[0].shape[0]
    for chunk in nb.prange(n_chunks):
        b0, b1 = chunk_bounds(n_batch, n_chunks, chunk)
        _sfm_chunk(b0, b1, *args)
