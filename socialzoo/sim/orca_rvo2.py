"""ORCA ``backend="rvo2"``: the compiled RVO2 library (float32) through ``pyrvo``.

Driven exactly as the reference software drives RVO2, one simulator per crowd: time
step dt, neighbour distance, max neighbours, both horizons, radius r + inflation, max
speed v0; agents added at their start (with their current velocity, 0 in the
reference), obstacles added as CCW vertex lists, then processed. Every substep: set the
preferred velocities from the current (read-back) positions, ``do_step``, read the
positions and velocities back. Positions are never written back, so repeated
``advance`` calls (the environment's one call per robot step) continue the same
simulators: at the next call an agent is written into RVO2 again only when its state was
changed from outside since we read it back (a respawn, a reset); a crowd whose every
agent changed, or any change of N, B, dt, radii, speeds or obstacles, gets a fresh
simulator, as a new rollout of the reference would.

The robot, when given, is one more RVO2 agent per crowd: before each ``do_step`` it is
placed at the robot's position with the held robot velocity (as its velocity and
preferred velocity), and parked far away while invisible; what RVO2 computes for it is
discarded (the robot moves p += u dt). With ``control="acceleration"`` the velocity and
position of every agent are written back each substep (the integration of
:mod:`socialzoo.sim.orca`).
"""

from __future__ import annotations

import weakref
from collections import OrderedDict

import numpy as np

from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.orca_kernels import scripted_pref_velocity_np
from socialzoo.sim.sfm import update_velocity_heading
from socialzoo.sim.substep import finish_substeps

#: Where an invisible robot waits inside RVO2 (m): beyond any neighbour distance.
PARKED = (1.0e6, 1.0e6)

RVO2_EXTRA_HINT = "pip install socialzoo[rvo2]"


def import_pyrvo():
    """Import pyrvo, or raise ImportError naming the ``rvo2`` extra."""
    try:
        import pyrvo
    except ImportError as exc:
        raise ImportError(
            "ORCA backend 'rvo2' needs the optional pyrvo package (RVO2 bindings); install "
            f"it with `{RVO2_EXTRA_HINT}`, or use backend='numba'"
        ) from exc
    return pyrvo


def _same_obstacles(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


class _SimulatorSet:
    """The RVO2 simulators of B crowds sharing one obstacle set, and what they hold."""

    def __init__(self, polygons: tuple[np.ndarray, ...]) -> None:
        self.polygons = tuple(np.array(poly) for poly in polygons)
        self.sims: list = []
        self.shape: tuple = ()
        self.position = np.empty((0, 0, 2))
        self.velocity = np.empty((0, 0, 2))
        self.radius = np.empty((0, 0))
        self.v_max = np.empty((0, 0))
        self.robot_radius = np.empty(0)


class Rvo2Crowds:
    """RVO2 simulators of B crowds, kept across ``advance`` calls.

    One simulator set is kept per obstacle set (by identity, the few most recent ones), so
    an environment that steps its episodes one by one with per-episode obstacles keeps
    one simulator per episode too.
    """

    #: Obstacle sets whose simulators are kept.
    MAX_SETS = 256

    def __init__(self, params: dict) -> None:
        self.pyrvo = import_pyrvo()
        self.params = params
        self._sets: OrderedDict[int, tuple[weakref.ref, _SimulatorSet]] = OrderedDict()

    def _new_sim(self, polygons, dt, position, velocity, radius, v_max, robot_radius, has_robot):
        p = self.params
        nd = float(p["neighbor_dist"])
        mn = int(p["max_neighbors"])
        tau = float(p["time_horizon"])
        tau_o = float(p["time_horizon_obst"])
        infl = float(p["radius_inflation"])
        sim = self.pyrvo.RVOSimulator(dt, nd, mn, tau, tau_o, 0.3 + infl, 1.0)
        for i in range(position.shape[0]):
            sim.add_agent(
                (float(position[i, 0]), float(position[i, 1])),
                nd,
                mn,
                tau,
                tau_o,
                float(radius[i]) + infl,
                float(v_max[i]),
                (float(velocity[i, 0]), float(velocity[i, 1])),
            )
        if has_robot:
            sim.add_agent(PARKED, nd, mn, tau, tau_o, float(robot_radius) + infl, 0.0, (0.0, 0.0))
        for poly in polygons:
            sim.add_obstacle([(float(x), float(y)) for x, y in poly])
        sim.process_obstacles()
        return sim

    def _simulator_set(self, obstacles: PackedObstacles) -> _SimulatorSet:
        key = id(obstacles)
        hit = self._sets.get(key)
        if (
            hit is not None
            and hit[0]() is obstacles
            and _same_obstacles(obstacles.polygons, hit[1].polygons)
        ):
            self._sets.move_to_end(key)
            return hit[1]
        sims = _SimulatorSet(obstacles.polygons)
        self._sets[key] = (weakref.ref(obstacles), sims)
        while len(self._sets) > self.MAX_SETS:
            self._sets.popitem(last=False)
        return sims

    def _sync(self, state, dt, obstacles: PackedObstacles, robot, has_robot) -> _SimulatorSet:
        """The simulators of ``obstacles``, updated so that they hold ``state``."""
        sims = self._simulator_set(obstacles)
        batch, n = state.batch_size, state.n_agents
        robot_radius = robot.radius if has_robot else np.zeros(batch)
        fresh = (
            sims.shape != (batch, n, dt, has_robot)
            or not np.array_equal(state.radius, sims.radius)
            or not np.array_equal(state.v_max, sims.v_max)
            or not np.array_equal(robot_radius, sims.robot_radius)
        )
        if fresh:
            sims.shape = (batch, n, dt, has_robot)
            sims.radius = state.radius.copy()
            sims.v_max = state.v_max.copy()
            sims.robot_radius = np.array(robot_radius, dtype=np.float64)
            sims.sims = [None] * batch
            changed = np.ones((batch, n), dtype=bool)
        else:
            changed = np.any(state.position != sims.position, axis=-1) | np.any(
                state.velocity != sims.velocity, axis=-1
            )
        for b in range(batch):
            if fresh or (n > 0 and changed[b].all()):
                sims.sims[b] = self._new_sim(
                    sims.polygons,
                    dt,
                    state.position[b],
                    state.velocity[b],
                    state.radius[b],
                    state.v_max[b],
                    robot_radius[b],
                    has_robot,
                )
                continue
            sim = sims.sims[b]
            for i in np.flatnonzero(changed[b]):
                sim.set_agent_position(
                    int(i), (float(state.position[b, i, 0]), float(state.position[b, i, 1]))
                )
                sim.set_agent_velocity(
                    int(i), (float(state.velocity[b, i, 0]), float(state.velocity[b, i, 1]))
                )
        return sims

    def advance(
        self,
        state,
        n_substeps,
        dt,
        obstacles: PackedObstacles,
        drive,
        robot,
        has_robot,
        recorder,
        min_dist,
    ) -> None:
        """Advance the crowds in place (the contract of ``MotionModel.advance``)."""
        sims = self._sync(state, dt, obstacles, robot, has_robot)
        p = self.params
        scale = p["pref_speed"] == "v_max"
        acceleration = p["control"] == "acceleration"
        gain = min(dt / float(p["delta"]), 1.0)
        batch, n = state.batch_size, state.n_agents
        pos, vel = state.position, state.velocity
        recording = recorder.position.shape[0] > 0
        for s in range(n_substeps):
            pref = scripted_pref_velocity_np(pos, state.goal, state.v_max, scale)
            pref = np.where(drive.given[..., None], drive.pref_velocity, pref)
            old_pos = pos.copy()
            old_vel = vel.copy()
            for b in range(batch):
                sim = sims.sims[b]
                for i in range(n):
                    sim.set_agent_pref_velocity(i, (float(pref[b, i, 0]), float(pref[b, i, 1])))
                if has_robot:
                    if robot.visible[b]:
                        rp = (float(robot.position[b, 0]), float(robot.position[b, 1]))
                        rv = (float(robot.velocity[b, 0]), float(robot.velocity[b, 1]))
                    else:
                        rp, rv = PARKED, (0.0, 0.0)
                    sim.set_agent_position(n, rp)
                    sim.set_agent_velocity(n, rv)
                    sim.set_agent_pref_velocity(n, rv)
                sim.do_step()
                for i in range(n):
                    pos[b, i] = sim.get_agent_position(i).to_tuple()
                    vel[b, i] = sim.get_agent_velocity(i).to_tuple()
            if acceleration:
                new_vel = old_vel + (vel - old_vel) * gain
                speed = np.linalg.norm(new_vel, axis=-1)
                over = speed > state.v_max
                new_vel[over] *= (state.v_max[over] / speed[over])[:, None]
                pos[...] = old_pos + old_vel * dt
                vel[...] = new_vel
                for b in range(batch):
                    sim = sims.sims[b]
                    for i in range(n):
                        sim.set_agent_position(i, (float(pos[b, i, 0]), float(pos[b, i, 1])))
                        sim.set_agent_velocity(i, (float(vel[b, i, 0]), float(vel[b, i, 1])))
                        # keep exactly what RVO2 holds (float32) as our state
                        pos[b, i] = sim.get_agent_position(i).to_tuple()
                        vel[b, i] = sim.get_agent_velocity(i).to_tuple()
            if recording:
                update_velocity_heading(vel, state.heading, state.angular_velocity, dt, 0, batch)
            finish_substeps(
                s,
                0,
                batch,
                pos,
                vel,
                state.heading,
                state.angular_velocity,
                robot.position,
                robot.velocity,
                robot.radius,
                state.radius,
                dt,
                has_robot,
                min_dist,
                recorder.position,
                recorder.velocity,
                recorder.heading,
                recorder.angular_velocity,
            )
        if not recording and n_substeps > 0:
            update_velocity_heading(
                vel, state.heading, state.angular_velocity, n_substeps * dt, 0, batch
            )
        sims.position = pos.copy()
        sims.velocity = vel.copy()
