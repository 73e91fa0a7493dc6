"""Per-step bookkeeping of the episode engine as numba kernels (vectorised over B).

A robot step at n = 5 humans costs ~20 µs of simulation; done with small numpy calls,
the reward, termination and observation bookkeeping around it cost ten times that.
These kernels do it in a few compiled calls. :mod:`socialzoo.envs.reward` documents the
reward rules; :func:`step_outcome` is their one implementation.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from socialzoo.envs.observations import AGENT_SIZE, OTHERS_START, ROBOT_SIZE, SELF_SIZE

NONE, SUCCESS, COLLISION, TIMEOUT = 0, 1, 2, 3


@nb.njit(cache=True, error_model="numpy")
def holonomic_velocity(action, v_max, heading, out):
    """Fill ``out`` [B, 2] with the velocities (m/s): ``action`` [B, 2] with its norm
    clipped to ``v_max``; ``heading`` [B] becomes the velocity angle wherever the robot
    moves (in place)."""
    n = action.shape[0]
    for b in range(n):
        vx = float(action[b, 0])
        vy = float(action[b, 1])
        speed = math.sqrt(vx * vx + vy * vy)
        if math.isinf(speed):  # |action| beyond ~1e154: the squares overflow
            speed = math.hypot(vx, vy)
        if speed > v_max:
            vx *= v_max / speed
            vy *= v_max / speed
        if speed > 1e-12:
            heading[b] = math.atan2(vy, vx)
        out[b, 0] = vx
        out[b, 1] = vy


@nb.njit(cache=True, inline="always", error_model="numpy")
def outcome_of(
    d,
    reached,
    timed_out,
    collided,
    success_reward,
    collision_penalty,
    discomfort_dist,
    discomfort_factor,
    robot_step,
    timeout_overrides,
):
    """(reward, outcome code) of one episode's step: :func:`step_outcome` for one entry."""
    r = 0.0
    if 0.0 <= d < discomfort_dist:
        r = (d - discomfort_dist) * discomfort_factor * robot_step
    code = TIMEOUT if timed_out else NONE
    if timeout_overrides and timed_out:
        r = 0.0
    elif collided:
        code = COLLISION
        r = collision_penalty
    elif reached:
        code = SUCCESS
        r = success_reward
    return r, code


@nb.njit(cache=True, error_model="numpy")
def step_outcome(
    distance,
    reached,
    timed_out,
    collided,
    success_reward,
    collision_penalty,
    discomfort_dist,
    discomfort_factor,
    robot_step,
    timeout_overrides,
):
    """Reward [B] and outcome code [B] of one step (rules in :mod:`socialzoo.envs.reward`).

    ``timeout_overrides`` is the lookahead mode (a timeout step gets reward 0 and ends
    before collision or success are looked at); otherwise a timeout only truncates, and a
    collision on the last step still counts as a collision.
    """
    n = distance.shape[0]
    reward = np.zeros(n)
    outcome = np.zeros(n, dtype=np.int64)
    for b in range(n):
        reward[b], outcome[b] = outcome_of(
            distance[b],
            reached[b],
            timed_out[b],
            collided[b],
            success_reward,
            collision_penalty,
            discomfort_dist,
            discomfort_factor,
            robot_step,
            timeout_overrides,
        )
    return reward, outcome


# -- observations: one kernel per block, writing where it is told --------------------------
# Written out with plain indexing: helpers taking row views cost a view and its reference
# counting per call, which tripled the batched human observations.


@nb.njit(cache=True, error_model="numpy")
def robot_features(robot_pos, robot_vel, robot_goal, robot_radius, v_max, heading, out):
    """Fill ``out`` [B, 9] with ROBOT_FEATURES."""
    for b in range(robot_pos.shape[0]):
        out[b, 0] = robot_pos[b, 0]
        out[b, 1] = robot_pos[b, 1]
        out[b, 2] = robot_vel[b, 0]
        out[b, 3] = robot_vel[b, 1]
        out[b, 4] = robot_goal[b, 0]
        out[b, 5] = robot_goal[b, 1]
        out[b, 6] = robot_radius[b]
        out[b, 7] = v_max
        out[b, 8] = heading[b]


@nb.njit(cache=True, error_model="numpy")
def agent_features(position, velocity, radius, heading, omega, out):
    """Fill ``out`` [B, 7N] with AGENT_FEATURES, human j at ``7j`` (a [B, N, 7] array
    reshaped, or the humans' part of the robot's flat observation)."""
    for b in range(position.shape[0]):
        for i in range(position.shape[1]):
            at = AGENT_SIZE * i
            out[b, at] = position[b, i, 0]
            out[b, at + 1] = position[b, i, 1]
            out[b, at + 2] = velocity[b, i, 0]
            out[b, at + 3] = velocity[b, i, 1]
            out[b, at + 4] = radius[b, i]
            out[b, at + 5] = heading[b, i]
            out[b, at + 6] = omega[b, i]


@nb.njit(cache=True, error_model="numpy")
def human_features(
    position,
    velocity,
    goal,
    radius,
    v_max,
    heading,
    omega,
    robot_pos,
    robot_vel,
    robot_radius,
    robot_visible,
    own,
    seen_robot,
    others,
):
    """Fill every human's observation: ``own`` [B, N, 10] (HUMAN_SELF_FEATURES),
    ``seen_robot`` [B, N, 6] (HUMAN_ROBOT_FEATURES, zeros when the robot is invisible) and
    ``others`` [B, N, 7(N-1)] (AGENT_FEATURES of every other human in index order, the
    k-th at ``7k``)."""
    n = position.shape[1]
    for b in range(position.shape[0]):
        visible = robot_visible[b]
        for i in range(n):
            own[b, i, 0] = position[b, i, 0]
            own[b, i, 1] = position[b, i, 1]
            own[b, i, 2] = velocity[b, i, 0]
            own[b, i, 3] = velocity[b, i, 1]
            own[b, i, 4] = goal[b, i, 0]
            own[b, i, 5] = goal[b, i, 1]
            own[b, i, 6] = radius[b, i]
            own[b, i, 7] = v_max[b, i]
            own[b, i, 8] = heading[b, i]
            own[b, i, 9] = omega[b, i]
            seen_robot[b, i, 0] = robot_pos[b, 0] if visible else 0.0
            seen_robot[b, i, 1] = robot_pos[b, 1] if visible else 0.0
            seen_robot[b, i, 2] = robot_vel[b, 0] if visible else 0.0
            seen_robot[b, i, 3] = robot_vel[b, 1] if visible else 0.0
            seen_robot[b, i, 4] = robot_radius[b] if visible else 0.0
            seen_robot[b, i, 5] = 1.0 if visible else 0.0
            at = 0
            for j in range(n):
                if j == i:
                    continue
                others[b, i, at] = position[b, j, 0]
                others[b, i, at + 1] = position[b, j, 1]
                others[b, i, at + 2] = velocity[b, j, 0]
                others[b, i, at + 3] = velocity[b, j, 1]
                others[b, i, at + 4] = radius[b, j]
                others[b, i, at + 5] = heading[b, j]
                others[b, i, at + 6] = omega[b, j]
                at += AGENT_SIZE


@nb.njit(cache=True, error_model="numpy")
def closest_boundary_points(point, edges, row, rows):
    """Write into ``rows`` [K, 7] (columns px, py) the point closest to ``point`` [2] (m) of
    every polygon or segment: ``edges`` [E, 4] are their edges (ax, ay, bx, by) and edge e
    belongs to the obstacle of row ``row[e]``. Rows that own no edge are left alone."""
    best = np.full(rows.shape[0], np.inf)
    px, py = point[0], point[1]
    for e in range(edges.shape[0]):
        ax, ay = edges[e, 0], edges[e, 1]
        dx, dy = edges[e, 2] - ax, edges[e, 3] - ay
        length2 = dx * dx + dy * dy
        t = ((px - ax) * dx + (py - ay) * dy) / length2 if length2 > 0.0 else 0.0
        t = min(max(t, 0.0), 1.0)
        cx, cy = ax + t * dx, ay + t * dy
        d2 = (cx - px) * (cx - px) + (cy - py) * (cy - py)
        k = row[e]
        if d2 < best[k]:
            best[k] = d2
            rows[k, 0] = cx
            rows[k, 1] = cy


@nb.njit(cache=True, error_model="numpy")
def observe(
    robot_pos,
    robot_vel,
    robot_goal,
    robot_radius,
    v_max,
    robot_heading,
    robot_visible,
    seen_pos,
    seen_vel,
    position,
    velocity,
    goal,
    radius,
    human_v_max,
    heading,
    omega,
    obstacle_rows,
    robot_out,
    humans_out,
):
    """Every agent's flat observation in one call (the ParallelEnv's layout), by the same
    kernels as the structured observations, on the blocks of the flat arrays.

    ``robot_out`` [B, 9 + 7(N + K)]: ROBOT_FEATURES, then AGENT_FEATURES of each human as
    the robot sees them (``seen_pos``/``seen_vel``, noisy or not), then the K rows of
    ``obstacle_rows`` [B, K, 7]. ``humans_out`` [B, N, 16 + 7(N-1)]: per human
    HUMAN_SELF_FEATURES, HUMAN_ROBOT_FEATURES, then AGENT_FEATURES of every other human in
    index order (true states).
    """
    n = position.shape[1]
    start = ROBOT_SIZE + AGENT_SIZE * n
    robot_features(
        robot_pos,
        robot_vel,
        robot_goal,
        robot_radius,
        v_max,
        robot_heading,
        robot_out[:, :ROBOT_SIZE],
    )
    agent_features(seen_pos, seen_vel, radius, heading, omega, robot_out[:, ROBOT_SIZE:start])
    for b in range(obstacle_rows.shape[0]):
        for k in range(obstacle_rows.shape[1]):
            for f in range(AGENT_SIZE):
                robot_out[b, start + AGENT_SIZE * k + f] = obstacle_rows[b, k, f]
    human_features(
        position,
        velocity,
        goal,
        radius,
        human_v_max,
        heading,
        omega,
        robot_pos,
        robot_vel,
        robot_radius,
        robot_visible,
        humans_out[:, :, :SELF_SIZE],
        humans_out[:, :, SELF_SIZE:OTHERS_START],
        humans_out[:, :, OTHERS_START:],
    )


@nb.njit(cache=True)
def record_step(
    b,
    k,
    robot_pos,
    robot_vel,
    human_pos,
    reward,
    min_dist,
    rec_robot_pos,
    rec_robot_vel,
    rec_human_pos,
    rec_rewards,
    rec_min_dist,
):
    """Store episode ``b`` after its step ``k`` in its record: robot and human positions
    and the robot velocity in row k, the step's reward and closest distance in row k - 1."""
    rec_robot_pos[k, 0] = robot_pos[b, 0]
    rec_robot_pos[k, 1] = robot_pos[b, 1]
    rec_robot_vel[k, 0] = robot_vel[b, 0]
    rec_robot_vel[k, 1] = robot_vel[b, 1]
    for i in range(human_pos.shape[1]):
        rec_human_pos[k, i, 0] = human_pos[b, i, 0]
        rec_human_pos[k, i, 1] = human_pos[b, i, 1]
    rec_rewards[k - 1] = reward[b]
    rec_min_dist[k - 1] = min_dist[b]


@nb.njit(cache=True, error_model="numpy")
def near_goal_slots(position, goal, trigger, out):
    """Write into ``out`` [B] the indices of the episodes where some human is within its
    trigger distance (``trigger`` [B, N], m, + 1e-9) of its goal (only there can the
    scenario's rules act); returns how many there are."""
    count = 0
    for b in range(position.shape[0]):
        for i in range(position.shape[1]):
            dist = math.hypot(goal[b, i, 0] - position[b, i, 0], goal[b, i, 1] - position[b, i, 1])
            if dist <= trigger[b, i] + 1e-9:
                out[count] = b
                count += 1
                break
    return count


@nb.njit(cache=True, error_model="numpy")
def finish_step(
    robot_end,
    robot_goal,
    robot_radius,
    distance,
    hit_obstacle,
    time,
    steps,
    discounted_return,
    needs_reset,
    reward,
    outcome,
    terminated,
    truncated,
    position,
    goal,
    trigger,
    near,
    lookahead,
    robot_step,
    time_limit,
    success_reward,
    collision_penalty,
    discomfort_dist,
    discomfort_factor,
    discount,
):
    """Close one robot step for B episodes, in place: advance ``time``/``steps``, decide
    success (``robot_end`` within the robot radius of its goal), timeout and collision
    (``distance`` < 0 or ``hit_obstacle``), add the discounted reward, and fill
    ``reward``/``outcome``/``terminated``/``truncated`` [B].

    ``robot_end`` is the robot's position after the step, or in the lookahead mode its
    planned end position; there the timeout fires at t >= time_limit - 1 s *before* the
    step. Also lists in ``near`` the episodes whose scenario rules may act (humans at
    ``position`` near ``goal``, see :func:`near_goal_slots`) and returns their count.
    """
    limit = time_limit - 1.0 if lookahead else time_limit
    for b in range(distance.shape[0]):
        dx = robot_end[b, 0] - robot_goal[b, 0]
        dy = robot_end[b, 1] - robot_goal[b, 1]
        reached = math.sqrt(dx * dx + dy * dy) < robot_radius[b]
        before = time[b]
        time[b] = before + robot_step
        steps[b] += 1
        timed_out = (before if lookahead else time[b]) >= limit - 1e-9
        collided = distance[b] < 0.0 or hit_obstacle[b]
        r, code = outcome_of(
            distance[b],
            reached,
            timed_out,
            collided,
            success_reward,
            collision_penalty,
            discomfort_dist,
            discomfort_factor,
            robot_step,
            lookahead,
        )
        reward[b] = r
        outcome[b] = code
        discounted_return[b] += discount ** (steps[b] - 1) * r
        truncated[b] = code == TIMEOUT
        terminated[b] = code != NONE and not truncated[b]
        needs_reset[b] = needs_reset[b] or terminated[b] or truncated[b]
    return near_goal_slots(position, goal, trigger, near)


@nb.njit(cache=True, error_model="numpy")
def finish_recorded_step(
    robot_end,
    robot_goal,
    robot_radius,
    distance,
    hit_obstacle,
    time,
    steps,
    discounted_return,
    needs_reset,
    reward,
    outcome,
    terminated,
    truncated,
    position,
    goal,
    trigger,
    near,
    lookahead,
    robot_step,
    time_limit,
    success_reward,
    collision_penalty,
    discomfort_dist,
    discomfort_factor,
    discount,
    robot_pos,
    robot_vel,
    min_dist,
    rec_robot_pos,
    rec_robot_vel,
    rec_human_pos,
    rec_rewards,
    rec_min_dist,
):
    """:func:`finish_step` of one recorded episode (B = 1) fused with its
    :func:`record_step` (one compiled call instead of two); returns the count of
    :func:`finish_step`. The humans are recorded before the scenario's rules run: the
    caller re-records them where the rules moved someone."""
    count = finish_step(
        robot_end,
        robot_goal,
        robot_radius,
        distance,
        hit_obstacle,
        time,
        steps,
        discounted_return,
        needs_reset,
        reward,
        outcome,
        terminated,
        truncated,
        position,
        goal,
        trigger,
        near,
        lookahead,
        robot_step,
        time_limit,
        success_reward,
        collision_penalty,
        discomfort_dist,
        discomfort_factor,
        discount,
    )
    record_step(
        0,
        steps[0],
        robot_pos,
        robot_vel,
        position,
        reward,
        min_dist,
        rec_robot_pos,
        rec_robot_vel,
        rec_human_pos,
        rec_rewards,
        rec_min_dist,
    )
    return count
