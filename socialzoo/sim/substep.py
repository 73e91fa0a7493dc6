"""Bookkeeping shared by every model kernel at the end of a substep (numba)."""

from __future__ import annotations

import math
import os

import numba as nb

#: Batches with at least this many crowds may be split across numba's threads.
PARALLEL_MIN_CROWDS = 8


def _threads_from_env() -> int:
    value = os.environ.get("SOCIALZOO_SIM_THREADS", "1")
    try:
        threads = int(value)
    except ValueError:
        raise ValueError(f"SOCIALZOO_SIM_THREADS must be an integer, got {value!r}") from None
    if threads < 1:
        raise ValueError(f"SOCIALZOO_SIM_THREADS must be >= 1, got {threads}")
    return threads


_SIM_THREADS = _threads_from_env()


def set_sim_threads(threads: int) -> None:
    """How many threads batched crowds (B >= 8) may be stepped on (default 1).

    Serial is the default because it is the fast choice whenever the cores are also busy
    with something else (an optimizer, evaluation workers): a parallel step waits for its
    slowest thread. On an otherwise idle machine 2 threads nearly double the batched
    throughput. Also settable by the environment variable ``SOCIALZOO_SIM_THREADS``.
    """
    global _SIM_THREADS
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1, got {threads!r}")
    _SIM_THREADS = threads


@nb.njit(cache=True, error_model="numpy")
def finish_substep(
    b,
    s,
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
):
    """Per-crowd form of :func:`finish_substeps` for kernels that loop crowd by crowd:
    ``pos`` etc. are the [N, ...] arrays of crowd ``b``, ``robot_pos``/``robot_vel`` its [2]."""
    if has_robot:
        robot_pos[0] += robot_vel[0] * dt
        robot_pos[1] += robot_vel[1] * dt
        best = min_robot_dist[b]
        for i in range(pos.shape[0]):
            dx = pos[i, 0] - robot_pos[0]
            dy = pos[i, 1] - robot_pos[1]
            best = min(best, math.sqrt(dx * dx + dy * dy) - radius[i] - robot_radius)
        min_robot_dist[b] = best
    if rec_pos.shape[0] > 0:
        for i in range(pos.shape[0]):
            rec_pos[s, b, i, 0] = pos[i, 0]
            rec_pos[s, b, i, 1] = pos[i, 1]
            rec_vel[s, b, i, 0] = vel[i, 0]
            rec_vel[s, b, i, 1] = vel[i, 1]
            rec_heading[s, b, i] = heading[i]
            rec_omega[s, b, i] = omega[i]


@nb.njit(cache=True, error_model="numpy")
def finish_substeps(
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
):
    """For crowds b0..b1-1 after substep ``s``: move the robot (p += u dt), lower
    ``min_robot_dist[b]`` to the smallest robot-human surface distance (m, negative when
    overlapping), and fill the recorder when it is not empty."""
    n = pos.shape[1]
    for bi in range(b0, b1):
        if has_robot:
            rx = robot_pos[bi, 0] + robot_vel[bi, 0] * dt
            ry = robot_pos[bi, 1] + robot_vel[bi, 1] * dt
            robot_pos[bi, 0] = rx
            robot_pos[bi, 1] = ry
            best = min_robot_dist[bi]
            rr = robot_radius[bi]
            for i in range(n):
                dx = pos[bi, i, 0] - rx
                dy = pos[bi, i, 1] - ry
                gap = math.sqrt(dx * dx + dy * dy) - radius[bi, i] - rr
                best = min(best, gap)
            min_robot_dist[bi] = best
        if rec_pos.shape[0] > 0:
            for i in range(n):
                rec_pos[s, bi, i, 0] = pos[bi, i, 0]
                rec_pos[s, bi, i, 1] = pos[bi, i, 1]
                rec_vel[s, bi, i, 0] = vel[bi, i, 0]
                rec_vel[s, bi, i, 1] = vel[bi, i, 1]
                rec_heading[s, bi, i] = heading[bi, i]
                rec_omega[s, bi, i] = omega[bi, i]


def thread_chunks(n_batch: int) -> int:
    """How many chunks to split B crowds into (1: run serially)."""
    if _SIM_THREADS <= 1 or n_batch < PARALLEL_MIN_CROWDS:
        return 1
    # numba.config sets its options with setattr at import (no stubs for them)
    n_threads: int = nb.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
    return max(1, min(_SIM_THREADS, n_threads, n_batch))
