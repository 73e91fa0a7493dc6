"""ORCA human model (RVO2 semantics), registered as ``"orca"``.

Each substep of length dt (s), for every crowd (simultaneous update, as RVO2's doStep):

    v'_i = ORCA(i)   from the old positions and velocities of all agents (and the robot)
    "velocity" control (RVO2, default):   v_i = v'_i;  p_i += v'_i dt
    "acceleration" control (the paper's u = (v' - v) / delta), explicit Euler in the
    force models' order:   p_i += v_i dt;  v_i += (v'_i - v_i) min(dt / delta, 1);
                           |v_i| <= v0
    (the gain is capped at 1 so that dt >= delta reduces to v_i = v'_i, never overshoots)

ORCA(i) is RVO2's per-agent step (see :mod:`socialzoo.sim.orca_kernels`): at most
``max_neighbors`` agents within ``neighbor_dist`` (m), obstacle edges within
``time_horizon_obst * v0 + r``, obstacle and agent half-planes with horizons
``time_horizon_obst`` / ``time_horizon`` (s; overlapping pairs use dt), then the 2-D
linear program over the disc |v| <= v0 from the preferred velocity, and the 3-D
fallback (obstacle lines hard) when it is infeasible. Agent radii are r +
``radius_inflation`` (m) inside ORCA, as the reference software adds agents to RVO2; the
radii reported and used for collisions stay r.

Preferred velocity: the given ``Drive`` where set, else the reference's scripted one
(:meth:`OrcaModel.scripted_intent`): the unit vector to the goal, the raw offset when
closer than 1 m; ``pref_speed="v_max"`` multiplies it by v0.

The robot, where visible, is one more ORCA agent for the humans: radius
r_robot + ``radius_inflation``, velocity the held robot velocity. The humans still take
only half of the avoidance against it (RVO2's reciprocity: they assume the robot does
the other half, although it keeps its velocity), which is what the reference gets by
adding the robot to RVO2 as an agent whose position and velocity it overwrites each
step; the ``"rvo2"`` backend does exactly that. :func:`orca_velocity` (or
:meth:`OrcaModel.robot_velocity`) gives the robot's own ORCA velocity with the humans as
neighbours, for the ORCA-robot baseline.

Heading (no state of its own): the velocity angle, kept while an agent stands still;
angular velocity: its wrapped change over the last substep when recording, else over
the whole ``advance`` call (as the force models report it).

Static obstacles are RVO2 obstacles: the CCW polygons of
:class:`~socialzoo.sim.obstacles.PackedObstacles` (circles as circumscribed 16-gons,
segments as 2-vertex obstacles a -> b -> a), see :mod:`socialzoo.sim.orca_obstacles`.

Backends (option ``backend``): ``"numba"`` (default; this float64 port, batched over
crowds, the crowds split across numba threads for B >= 8) or ``"rvo2"`` (the compiled
RVO2 library through the optional ``pyrvo`` package, float32, one simulator per crowd
driven as the reference software drives it; see :mod:`socialzoo.sim.orca_rvo2`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import partial

import numba as nb
import numpy as np

from socialzoo.sim.force_models import kernel_io
from socialzoo.sim.forces import chunk_bounds
from socialzoo.sim.models import SteppedModel, register_model, resolve_params
from socialzoo.sim.obstacles import PackedObstacles, pack_obstacles
from socialzoo.sim.orca_kernels import (
    keep_alive,
    scripted_pref_velocity,
    scripted_pref_velocity_np,
    solve_agents,
    solver_scratch,
    unmanaged,
    workspace,
    workspace_views,
)
from socialzoo.sim.orca_obstacles import OrcaObstacles, orca_obstacles
from socialzoo.sim.sfm import update_velocity_heading
from socialzoo.sim.substep import finish_substeps, thread_chunks

#: Reference-software defaults (SI units); each can be overridden via ``params``.
ORCA_DEFAULTS: dict[str, float | str] = {
    "neighbor_dist": 10.0,  # m, agents farther than this are ignored
    "max_neighbors": 10,  # closest agents considered (integer >= 0)
    "time_horizon": 5.0,  # s, agent-agent avoidance horizon
    "time_horizon_obst": 5.0,  # s, agent-obstacle avoidance horizon
    "radius_inflation": 0.01,  # m, added to every radius inside ORCA
    "delta": 0.01,  # s, proportional-control time of control="acceleration"
    "backend": "numba",  # "numba" (this port) | "rvo2" (pyrvo, the compiled RVO2)
    "control": "velocity",  # "velocity" (RVO2: v = v') | "acceleration" (u = (v' - v)/delta)
    "pref_speed": "unit",  # "unit" (reference) | "v_max" (unit vector scaled by v0)
}

ORCA_CHOICES: dict[str, tuple[str, ...]] = {
    "backend": ("numba", "rvo2"),
    "control": ("velocity", "acceleration"),
    "pref_speed": ("unit", "v_max"),
}

ORCA_POSITIVE = ("time_horizon", "time_horizon_obst", "delta")

#: Parameters :func:`orca_velocity` takes (the others only concern the crowd model).
SOLVER_PARAMS = (
    "neighbor_dist",
    "max_neighbors",
    "time_horizon",
    "time_horizon_obst",
    "radius_inflation",
)


def resolve_orca_params(params: Mapping[str, object] | None) -> dict[str, float | str]:
    """Validate ORCA parameters (ValueError on unknown names or bad values)."""
    resolved = resolve_params("orca", ORCA_DEFAULTS, ORCA_CHOICES, ORCA_POSITIVE, params)
    max_nb = resolved["max_neighbors"]
    if float(max_nb) != math.floor(float(max_nb)):
        raise ValueError(
            f"parameter 'max_neighbors' of model 'orca' must be an integer, got {max_nb!r}"
        )
    resolved["max_neighbors"] = int(max_nb)
    return resolved


@nb.njit(cache=True, error_model="numpy")
def _orca_chunk(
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
    geom,
    link,
    tree,
    n_substeps,
    dt,
    neighbor_dist,
    max_neighbors,
    time_horizon,
    time_horizon_obst,
    radius_inflation,
    pref_scale_vmax,
    acceleration,
    delta,
    min_robot_dist,
    rec_pos,
    rec_vel,
    rec_heading,
    rec_omega,
):
    """Advance crowds b0..b1-1 by ``n_substeps`` ORCA substeps in place."""
    n = pos.shape[1]
    n_vert = geom.shape[0]
    fbuf, ibuf = workspace(n + 1, max_neighbors, n_vert)
    (
        cand_pos,
        cand_vel,
        cand_rad,
        pref,
        vmax,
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
    ) = workspace_views(fbuf, ibuf, n + 1, max_neighbors, n_vert)
    no_lines = np.empty((0, 0, 4))
    no_info = np.empty((0, 3), np.int64)
    geom = unmanaged(geom)
    link = unmanaged(link)
    tree = unmanaged(tree)
    starts[0] = 0
    n_solve[0] = n
    inv_tau = 1.0 / time_horizon
    inv_tau_obst = 1.0 / time_horizon_obst
    inv_dt = 1.0 / dt
    nd_sq = neighbor_dist * neighbor_dist
    gain = min(dt / delta, 1.0)
    recording = rec_pos.shape[0] > 0
    for s in range(n_substeps):
        for bi in range(b0, b1):
            for i in range(n):
                px = pos[bi, i, 0]
                py = pos[bi, i, 1]
                cand_pos[i, 0] = px
                cand_pos[i, 1] = py
                cand_vel[i, 0] = vel[bi, i, 0]
                cand_vel[i, 1] = vel[bi, i, 1]
                cand_rad[i] = radius[bi, i] + radius_inflation
                vmax[i] = v_max[bi, i]
                if pref_given[bi, i]:
                    pref[i, 0] = pref_vel[bi, i, 0]
                    pref[i, 1] = pref_vel[bi, i, 1]
                else:
                    pref[i, 0], pref[i, 1] = scripted_pref_velocity(
                        px, py, goal[bi, i, 0], goal[bi, i, 1], vmax[i], pref_scale_vmax
                    )
            starts[1] = n
            if has_robot and robot_visible[bi]:
                cand_pos[n, 0] = robot_pos[bi, 0]
                cand_pos[n, 1] = robot_pos[bi, 1]
                cand_vel[n, 0] = robot_vel[bi, 0]
                cand_vel[n, 1] = robot_vel[bi, 1]
                cand_rad[n] = robot_radius[bi] + radius_inflation
                starts[1] = n + 1
            solve_agents(
                starts,
                n_solve,
                cand_pos,
                cand_vel,
                cand_rad,
                pref,
                vmax,
                nd_sq,
                max_neighbors,
                geom,
                link,
                tree,
                inv_tau,
                inv_tau_obst,
                time_horizon_obst,
                inv_dt,
                nb_idx,
                nb_dist,
                ob_idx,
                ob_dist,
                stack,
                lines,
                proj,
                new_vel,
                no_lines,
                no_info,
            )
            for i in range(n):
                nvx = new_vel[i, 0]
                nvy = new_vel[i, 1]
                if acceleration:
                    vx = vel[bi, i, 0]
                    vy = vel[bi, i, 1]
                    pos[bi, i, 0] += vx * dt
                    pos[bi, i, 1] += vy * dt
                    nvx = vx + (nvx - vx) * gain
                    nvy = vy + (nvy - vy) * gain
                    speed = math.sqrt(nvx * nvx + nvy * nvy)
                    if speed > vmax[i]:
                        scale = vmax[i] / speed
                        nvx *= scale
                        nvy *= scale
                else:
                    pos[bi, i, 0] += nvx * dt
                    pos[bi, i, 1] += nvy * dt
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
    keep_alive(fbuf, ibuf)


@nb.njit(cache=True, parallel=True)
def orca_advance_parallel(n_chunks, *args):
    """As ``_orca_chunk(0, B, *args)``, with the crowds split into ``n_chunks`` parallel
    chunks (one numba thread each)."""
    n_batch = args[0].shape[0]
    for chunk in nb.prange(n_chunks):
        b0, b1 = chunk_bounds(n_batch, n_chunks, chunk)
        _orca_chunk(b0, b1, *args)


def _solve_problems(
    position,
    velocity,
    pref_velocity,
    radius,
    max_speed,
    others_position,
    others_velocity,
    others_radius,
    others_mask,
    obstacles,
    dt,
    p,
    with_lines,
):
    """One agent per problem (row b) against its masked neighbours, radii as given.

    Flattens the problems (agent first, then its neighbours) and runs
    :func:`~socialzoo.sim.orca_kernels.solve_agents` on all of them in one call.
    Returns (velocities [B, 2], lines [B, L, 4] or None, info [B, 3] or None).
    """
    n_batch, m = others_mask.shape
    counts = 1 + others_mask.sum(axis=1)
    starts = np.zeros(n_batch + 1, dtype=np.int64)
    np.cumsum(counts, out=starts[1:])
    rows = int(starts[-1])
    first = starts[:-1]
    keep = np.ones((n_batch, m + 1), dtype=bool)
    keep[:, 1:] = others_mask
    keep = keep.ravel()
    cand_pos = np.concatenate([position[:, None], others_position], axis=1).reshape(-1, 2)[keep]
    cand_vel = np.concatenate([velocity[:, None], others_velocity], axis=1).reshape(-1, 2)[keep]
    cand_rad = np.concatenate([radius[:, None], others_radius], axis=1).reshape(-1)[keep]
    pref = np.zeros((rows, 2))
    pref[first] = pref_velocity
    vmax = np.zeros(rows)
    vmax[first] = max_speed
    ob = obstacles
    max_nb = int(p["max_neighbors"])
    scratch = solver_scratch(rows, max_nb, ob.n_vertices)
    out = np.zeros((rows, 2))
    if with_lines:
        lines = np.zeros((n_batch, scratch[5].shape[0], 4))
        info = np.zeros((n_batch, 3), dtype=np.int64)
    else:
        lines = np.zeros((0, 0, 4))
        info = np.zeros((0, 3), dtype=np.int64)
    tau_obst = float(p["time_horizon_obst"])
    nd = float(p["neighbor_dist"])
    solve_agents(
        starts,
        np.ones(n_batch, dtype=np.int64),
        cand_pos,
        cand_vel,
        cand_rad,
        pref,
        vmax,
        nd * nd,
        max_nb,
        ob.geom,
        ob.link,
        ob.tree,
        1.0 / float(p["time_horizon"]),
        1.0 / tau_obst,
        tau_obst,
        1.0 / float(dt),
        *scratch,
        out,
        lines,
        info,
    )
    return out[first], (lines if with_lines else None), (info if with_lines else None)


@dataclass(frozen=True)
class OrcaSolution:
    """One agent's ORCA step, for inspection and tests.

    Attributes:
        velocity: [2] new velocity (m/s).
        lines: [L, 4] half-planes (point_x, point_y, dir_x, dir_y); v is admissible when
            det(dir, point - v) <= 0. The obstacle lines come first.
        n_obstacle_lines: how many of ``lines`` come from obstacles.
        lp2_fail: index of the line the 2-D program failed on; ``len(lines)`` when it
            was feasible (then the 3-D fallback was not used).
    """

    velocity: np.ndarray
    lines: np.ndarray
    n_obstacle_lines: int
    lp2_fail: int

    @property
    def feasible(self) -> bool:
        return self.lp2_fail == self.lines.shape[0]


def _solver_params(params: Mapping[str, object] | None) -> dict[str, float | str]:
    unknown = sorted(set(params or {}) - set(SOLVER_PARAMS))
    if unknown:
        raise ValueError(f"unknown ORCA solver parameters {unknown}; valid: {list(SOLVER_PARAMS)}")
    return resolve_orca_params(params)


def orca_solve(
    position,
    velocity,
    pref_velocity,
    radius,
    max_speed,
    others_position=(),
    others_velocity=(),
    others_radius=(),
    obstacles=None,
    dt: float = 0.01,
    params: Mapping[str, object] | None = None,
) -> OrcaSolution:
    """ORCA step of a single agent with its half-planes (radii inflated as in the model).

    Args:
        position, velocity, pref_velocity: [2] m, m/s, m/s.
        radius: m (``radius_inflation`` is added).  max_speed: m/s.
        others_position, others_velocity: [M, 2] the possible neighbours.
        others_radius: [M] m (inflated too).
        obstacles: obstacle dicts, :class:`PackedObstacles` or :class:`OrcaObstacles`.
        dt: time step (s), the horizon of overlapping pairs.
        params: solver parameters (:data:`SOLVER_PARAMS`).
    """
    p = _solver_params(params)
    infl = float(p["radius_inflation"])
    others_position = np.asarray(others_position, dtype=np.float64).reshape(1, -1, 2)
    m = others_position.shape[1]
    vel, lines, info = _solve_problems(
        np.asarray(position, dtype=np.float64).reshape(1, 2),
        np.asarray(velocity, dtype=np.float64).reshape(1, 2),
        np.asarray(pref_velocity, dtype=np.float64).reshape(1, 2),
        np.array([float(radius) + infl]),
        np.array([float(max_speed)]),
        others_position,
        np.asarray(others_velocity, dtype=np.float64).reshape(1, m, 2),
        np.asarray(others_radius, dtype=np.float64).reshape(1, m) + infl,
        np.ones((1, m), dtype=bool),
        _as_orca_obstacles(obstacles),
        dt,
        p,
        True,
    )
    n_lines, n_obst, fail = (int(x) for x in info[0])
    return OrcaSolution(vel[0], lines[0, :n_lines].copy(), n_obst, fail)


def _as_orca_obstacles(obstacles) -> OrcaObstacles:
    if obstacles is None or isinstance(obstacles, PackedObstacles | OrcaObstacles):
        return orca_obstacles(obstacles)
    return orca_obstacles(pack_obstacles(obstacles))


def orca_velocity(
    position,
    velocity,
    pref_velocity,
    radius,
    max_speed,
    others_position,
    others_velocity,
    others_radius,
    others_mask=None,
    obstacles=None,
    dt: float = 0.01,
    params: Mapping[str, object] | None = None,
    safety_space: float = 0.0,
) -> np.ndarray:
    """ORCA velocity of one agent per crowd (the robot) with the humans as neighbours.

    The agent and its neighbours are RVO2 agents with radius r + ``radius_inflation`` +
    ``safety_space`` (as the CrowdNav ORCA policy adds them); the agent takes half of
    the avoidance, assuming the humans reciprocate.

    Args:
        position, velocity, pref_velocity: [B, 2] (or [2]) m, m/s, m/s.
        radius, max_speed: [B] (or scalar) m, m/s.
        others_position, others_velocity: [B, M, 2] (or [M, 2]).
        others_radius: [B, M] (or [M]) m.
        others_mask: [B, M] bool, the neighbours that exist / are seen (default all).
        obstacles: obstacle dicts, :class:`PackedObstacles` or :class:`OrcaObstacles`.
        dt: time step (s): overlapping pairs resolve within it.
        params: solver parameters by name (:data:`SOLVER_PARAMS`, ORCA defaults).
        safety_space: extra radius (m) for everybody.

    Returns:
        [B, 2] (or [2]) float64 new velocities (m/s), |v| <= max_speed.
    """
    p = _solver_params(params)
    single = np.ndim(position) == 1
    position = np.atleast_2d(np.asarray(position, dtype=np.float64))
    n_batch = position.shape[0]
    velocity = np.asarray(velocity, dtype=np.float64).reshape(n_batch, 2)
    pref_velocity = np.asarray(pref_velocity, dtype=np.float64).reshape(n_batch, 2)
    pad = float(p["radius_inflation"]) + float(safety_space)
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), (n_batch,)) + pad
    max_speed = np.broadcast_to(np.asarray(max_speed, dtype=np.float64), (n_batch,))
    others_position = np.asarray(others_position, dtype=np.float64)
    m = others_position.size // (2 * n_batch)
    others_position = others_position.reshape(n_batch, m, 2)
    others_velocity = np.asarray(others_velocity, dtype=np.float64).reshape(n_batch, m, 2)
    others_radius = np.asarray(others_radius, dtype=np.float64).reshape(n_batch, m) + pad
    if others_mask is None:
        others_mask = np.ones((n_batch, m), dtype=bool)
    others_mask = np.asarray(others_mask, dtype=bool).reshape(n_batch, m)
    out, _, _ = _solve_problems(
        position,
        velocity,
        pref_velocity,
        radius,
        max_speed,
        others_position,
        others_velocity,
        others_radius,
        others_mask,
        _as_orca_obstacles(obstacles),
        dt,
        p,
        False,
    )
    return out[0] if single else out


@register_model("orca")
class OrcaModel(SteppedModel):
    """ORCA (RVO2) humans; see the module docstring for the step and the options."""

    defaults = ORCA_DEFAULTS
    choices = ORCA_CHOICES
    positive = ORCA_POSITIVE

    def __init__(self, params: Mapping[str, object] | None = None) -> None:
        self.params = resolve_orca_params(params)
        self._rvo2 = None
        if self.params["backend"] == "rvo2":
            from socialzoo.sim.orca_rvo2 import Rvo2Crowds

            self._rvo2 = Rvo2Crowds(self.params)  # raises ImportError without pyrvo

    def stepper(
        self,
        state,
        n_substeps,
        dt,
        obstacles: PackedObstacles,
        drive=None,
        robot=None,
        recorder=None,
    ):
        drive, robot, has_robot, recorder, min_dist = kernel_io(state, drive, robot, recorder)
        if self._rvo2 is not None:
            return partial(
                self._rvo2.advance,
                state,
                int(n_substeps),
                float(dt),
                obstacles,
                drive,
                robot,
                has_robot,
                recorder,
                min_dist,
            ), min_dist
        p = self.params
        ob = orca_obstacles(obstacles)
        chunks = thread_chunks(state.batch_size)
        args = (
            state.position,
            state.velocity,
            state.heading,
            state.angular_velocity,
            state.goal,
            state.radius,
            state.v_max,
            drive.pref_velocity,
            drive.given,
            robot.position,
            robot.velocity,
            robot.radius,
            robot.visible,
            has_robot,
            ob.geom,
            ob.link,
            ob.tree,
            int(n_substeps),
            float(dt),
            float(p["neighbor_dist"]),
            int(p["max_neighbors"]),
            float(p["time_horizon"]),
            float(p["time_horizon_obst"]),
            float(p["radius_inflation"]),
            p["pref_speed"] == "v_max",
            p["control"] == "acceleration",
            float(p["delta"]),
            min_dist,
            recorder.position,
            recorder.velocity,
            recorder.heading,
            recorder.angular_velocity,
        )
        if chunks > 1:
            return partial(orca_advance_parallel, chunks, *args), min_dist
        # the serial kernel is the chunk kernel itself (one compiled entry less)
        return partial(_orca_chunk, 0, state.batch_size, *args), min_dist

    def scripted_intent(
        self, position: np.ndarray, goal: np.ndarray, radius: np.ndarray, v_max: np.ndarray
    ) -> np.ndarray:
        """The reference's ORCA preferred velocity [..., 2] (m/s): unit vector to the goal,
        the raw offset within 1 m of it, times v0 with ``pref_speed="v_max"``."""
        scale = self.params["pref_speed"] == "v_max"
        return scripted_pref_velocity_np(position, goal, v_max, scale)

    def robot_velocity(
        self,
        robot,
        pref_velocity,
        state,
        obstacles=None,
        dt: float = 0.01,
        max_speed=1.0,
        safety_space: float = 0.0,
    ) -> np.ndarray:
        """The robot's own ORCA velocity [B, 2] (m/s) with the humans as neighbours.

        Uses this model's solver parameters; ``robot`` is a
        :class:`~socialzoo.sim.state.RobotState` (its velocity is the current one),
        ``pref_velocity`` [B, 2], ``state`` the crowds, ``max_speed`` [B] or scalar.
        """
        return orca_velocity(
            robot.position,
            robot.velocity,
            pref_velocity,
            robot.radius,
            max_speed,
            state.position,
            state.velocity,
            state.radius,
            None,
            obstacles,
            dt,
            {k: self.params[k] for k in SOLVER_PARAMS},
            safety_space,
        )
