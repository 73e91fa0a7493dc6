"""Headed Social Force Model (Farina et al. 2017) and the study's modified heading.

State per agent: position p, heading theta, body-frame velocity v^B = (v_f, v_o),
angular velocity omega. With R(theta) = [r_f, r_o] and the SFM forces F_d (desired),
F_soc (pairs and visible robot) and F_obs (static obstacles), each substep:

    u_f    = (F_d + F_obs + F_soc) . r_f
    u_o    = k_o (F_obs + F_soc) . r_o - k_d v_o
    F      = F_d                      ("hsfm_original": the desired force)
           = F_d + F_obs + F_soc      ("hsfm": the study's modified heading)
    theta_d = angle(F),  k_theta = I k_lambda |F|,
    k_omega = I (1 + alpha) sqrt(k_lambda |F| / alpha)
    torque = -k_theta wrap(theta - theta_d) - k_omega omega,   I = inertia_factor m r^2

then explicit Euler in the reference software's order:

    p += R(theta) v^B dt;  theta = wrap(theta + omega dt);  v^B += u^B / m dt;
    omega += torque / I dt;  |v^B| <= v0;  v = R(theta) v^B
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
from socialzoo.sim.sfm import SFM_CHOICES, SFM_DEFAULTS
from socialzoo.sim.substep import finish_substeps

HSFM_DEFAULTS: dict[str, float | str] = {
    **SFM_DEFAULTS,
    "k_o": 1.0,  # orthogonal force gain (-)
    "k_d": 500.0,  # orthogonal damping, kg/s
    "alpha": 3.0,  # heading-controller shape (-)
    "k_lambda": 0.1,  # heading-controller gain, 1/(N m^2 ... ) as in the reference
    "inertia_factor": 0.5,  # I = inertia_factor * m * r^2 (kg m^2)
}

HSFM_CHOICES = SFM_CHOICES


@nb.njit(cache=True, error_model="numpy")
def _hsfm_chunk(
    b0,
    b1,
    pos,
    vel,
    heading,
    omega,
    body_vel,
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
    k_o,
    k_d,
    alpha,
    k_lambda,
    inertia_factor,
    total_force_heading,
    min_robot_dist,
    rec_pos,
    rec_vel,
    rec_heading,
    rec_omega,
):
    """Advance crowds b0..b1-1 by ``n_substeps`` HSFM substeps in place."""
    n = pos.shape[1]
    f_int = np.empty((pos.shape[0], n, 2))  # interaction forces: pairs + robot + obstacles
    buffers = pair_buffers(b1 - b0, n, has_robot)
    cos_th = np.cos(heading)
    sin_th = np.sin(heading)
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
            f_int,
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
            f_int,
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
                fdx = 0.0
                fdy = 0.0
                if active:
                    fdx = mass * (vdx - vx) / tau
                    fdy = mass * (vdy - vy) / tau
                fix = f_int[bi, i, 0]
                fiy = f_int[bi, i, 1]
                cth = cos_th[bi, i]
                sth = sin_th[bi, i]
                th = heading[bi, i]
                om = omega[bi, i]
                vf = body_vel[bi, i, 0]
                vo = body_vel[bi, i, 1]
                u_f = (fdx + fix) * cth + (fdy + fiy) * sth
                u_o = k_o * (-fix * sth + fiy * cth) - k_d * vo
                if total_force_heading:
                    gx = fdx + fix
                    gy = fdy + fiy
                else:
                    gx = fdx
                    gy = fdy
                magnitude = math.sqrt(gx * gx + gy * gy)
                inertia = inertia_factor * mass * radius[bi, i] * radius[bi, i]
                k_theta = inertia * k_lambda * magnitude
                k_omega = inertia * (1.0 + alpha) * math.sqrt(k_lambda * magnitude / alpha)
                torque = -k_theta * wrap(th - math.atan2(gy, gx)) - k_omega * om
                # explicit Euler in the reference order
                pos[bi, i, 0] += vx * dt
                pos[bi, i, 1] += vy * dt
                th = wrap(th + om * dt)
                vf += u_f / mass * dt
                vo += u_o / mass * dt
                omega[bi, i] = om + torque / inertia * dt
                speed = math.sqrt(vf * vf + vo * vo)
                vmax = v_max[bi, i]
                if speed > vmax:
                    scale = vmax / speed
                    vf *= scale
                    vo *= scale
                body_vel[bi, i, 0] = vf
                body_vel[bi, i, 1] = vo
                heading[bi, i] = th
                cth = math.cos(th)
                sth = math.sin(th)
                cos_th[bi, i] = cth
                sin_th[bi, i] = sth
                vel[bi, i, 0] = cth * vf - sth * vo
                vel[bi, i, 1] = sth * vf + cth * vo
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


@nb.njit(cache=True)
def hsfm_advance(n_chunks, *args):
    """Advance B crowds (arrays [B, N, ...]) by HSFM substeps in place, serially."""
    _hsfm_chunk(0, args[0].shape[0], *args)


@nb.njit(cache=True, parallel=True)
def hsfm_advance_parallel(n_chunks, *args):
    """As :func:`hsfm_advance`, with the crowds split into ``n_chunks`` parallel chunks."""
    n_batch = args[0].shape[0]
    for chunk in nb.prange(n_chunks):
        b0, b1 = chunk_bounds(n_batch, n_chunks, chunk)
        _hsfm_chunk(b0, b1, *args)
