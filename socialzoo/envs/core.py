"""The batched episode engine behind every environment view.

:class:`SocialNavCore` holds B independent episodes (the PettingZoo env uses B = 1, the
torchrl batched env B > 1): the crowd state on the batched simulator, the robot, the
scenario layouts, one random stream per episode, time, reward and recording. It is the
single source of truth; the ParallelEnv, the Gymnasium view and the torchrl env only
convert to and from their APIs.

One :meth:`step` (one robot decision, ``robot_step`` s):
1. the robot action becomes a velocity u held over the step (holonomic / unicycle /
   discrete); in ``"lookahead"`` reward mode the reward is computed now, before moving;
2. the humans' intents: given actions are preferred velocities (norm clipped to v0);
   missing ones, and given ones equal to the scripted intent, are scripted;
3. ``substeps`` model substeps of ``human_dt``: the kernels move the humans and the robot
   (p += u dt) together and report the closest robot-human surface distance;
4. the scenario's rules (goal lists, respawns) run, time advances, and in ``"substeps"``
   mode the reward is computed from the substeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.noise import noisy_relative
from socialzoo.envs.reward import (
    COLLISION,
    NONE,
    OUTCOME_NAMES,
    TIMEOUT,
    lookahead_min_distance,
    step_reward,
)
from socialzoo.envs.robot import clip_norm, discrete_action_set, unicycle_velocity
from socialzoo.metrics import EpisodeRecord
from socialzoo.scenarios import Layout, make_scenario
from socialzoo.sim import CrowdState, Drive, RobotState, make_model, pack_obstacles
from socialzoo.sim.obstacles import PackedObstacles

#: Features of the robot's own state in its observation (world frame, SI units).
ROBOT_FEATURES = ("px", "py", "vx", "vy", "gx", "gy", "radius", "v_max", "heading")
#: Features of every observed agent (a human, as seen by the robot or by another human).
AGENT_FEATURES = ("px", "py", "vx", "vy", "radius", "heading", "omega")
#: Features of a human's own state in its observation.
HUMAN_SELF_FEATURES = ("px", "py", "vx", "vy", "gx", "gy", "radius", "v_max", "heading",
                       "omega")
#: Features of the robot in a human's observation (all 0 when the robot is invisible).
HUMAN_ROBOT_FEATURES = ("px", "py", "vx", "vy", "radius", "visible")

#: An external human action within this distance (m/s) of the scripted intent is treated
#: as scripted (covers float32 round-off of observations and actions).
SCRIPTED_MATCH_TOL = 1e-5


@dataclass
class StepResult:
    """What one :meth:`SocialNavCore.step` produced, per episode ([B] arrays)."""

    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    outcome: np.ndarray
    min_distance: np.ndarray
    human_reward: np.ndarray  # [B, N]


class SocialNavCore:
    """B independent social-navigation episodes stepped together."""

    def __init__(self, config: EnvConfig, batch_size: int = 1, record: bool = False) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size!r}")
        self.config = config
        self.batch_size = batch_size
        self.n_humans = config.n_humans
        self.record = record
        self.scenario = make_scenario(config.scenario, **config.scenario_params)
        self.model = make_model(config.human_model, config.human_model_params)
        b, n = batch_size, config.n_humans
        self.rngs = [np.random.default_rng() for _ in range(b)]
        # observation noise has its own streams so the crowd is the same with or without it
        self.noise_rngs = [np.random.default_rng() for _ in range(b)]
        self.layouts: list[Layout | None] = [None] * b
        self.obstacles: list[PackedObstacles] = [pack_obstacles(None)] * b
        self.state = CrowdState(
            position=np.zeros((b, n, 2)), velocity=np.zeros((b, n, 2)), heading=np.zeros((b, n)),
            angular_velocity=np.zeros((b, n)), body_velocity=np.zeros((b, n, 2)),
            goal=np.zeros((b, n, 2)), radius=np.full((b, n), 0.3), v_max=np.ones((b, n)),
        )
        self.robot = RobotState(
            position=np.zeros((b, 2)), velocity=np.zeros((b, 2)),
            radius=np.full(b, config.robot_radius),
            visible=np.full(b, bool(config.robot_visible)),
        )
        self.robot_heading = np.zeros(b)
        self.robot_start = np.zeros((b, 2))
        self.robot_goal = np.zeros((b, 2))
        self.time = np.zeros(b)
        self.steps = np.zeros(b, dtype=np.int64)
        self.discounted_return = np.zeros(b)
        self.needs_reset = np.ones(b, dtype=bool)
        self.action_set = discrete_action_set(config.robot_v_max)
        self.external = np.zeros(n, dtype=bool)
        for name in config.external_humans:
            self.external[int(name.split("_")[1])] = True
        self._drive = Drive.scripted(b, n)
        self._records: list[dict[str, list] | None] = [None] * b
        self.finished_records: list[EpisodeRecord | None] = [None] * b

    # -- episodes ---------------------------------------------------------------------------

    def reset(self, index: int, seed: int | None = None) -> Layout:
        """Start a new episode in slot ``index``; ``seed`` restarts that slot's stream."""
        if seed is not None:
            self.rngs[index] = np.random.default_rng(seed)
        layout = self.scenario.sample(self.n_humans, self.rngs[index],
                                      randomize_attributes=self.config.randomize_attributes)
        self.layouts[index] = layout
        self.noise_rngs[index] = np.random.default_rng(self.rngs[index].integers(2**63))
        self.obstacles[index] = pack_obstacles(layout.obstacles)
        s = self.state
        s.position[index] = layout.position
        s.velocity[index] = 0.0
        s.body_velocity[index] = 0.0
        s.angular_velocity[index] = 0.0
        s.goal[index] = layout.goal
        s.radius[index] = layout.radius
        s.v_max[index] = layout.v_max
        to_goal = layout.goal - layout.position
        s.heading[index] = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        self.robot.position[index] = layout.robot_start
        self.robot.velocity[index] = 0.0
        self.robot.radius[index] = layout.robot_radius
        self.robot_start[index] = layout.robot_start
        self.robot_goal[index] = layout.robot_goal
        direction = layout.robot_goal - layout.robot_start
        self.robot_heading[index] = np.arctan2(direction[1], direction[0])
        self.time[index] = 0.0
        self.steps[index] = 0
        self.discounted_return[index] = 0.0
        self.needs_reset[index] = False
        self.finished_records[index] = None
        if self.record:
            self._records[index] = {"robot_position": [layout.robot_start.copy()],
                                    "robot_velocity": [np.zeros(2)],
                                    "human_position": [layout.position.copy()],
                                    "human_velocity": [np.zeros_like(layout.position)],
                                    "rewards": [], "min_step_distance": []}
        return layout

    # -- actions ----------------------------------------------------------------------------

    def robot_velocity(self, action: np.ndarray) -> np.ndarray:
        """Velocities [B, 2] (m/s) held over the step for robot actions ([B, 2] or [B])."""
        cfg = self.config
        if cfg.robot_kinematics == "unicycle":
            velocity, self.robot_heading = unicycle_velocity(
                self.robot_heading, action, cfg.robot_v_max, cfg.robot_omega_max,
                cfg.robot_step)
            return velocity
        if cfg.action_type == "discrete":
            velocity = self.action_set[action.astype(np.int64)]
        else:
            velocity = clip_norm(action.astype(np.float64), cfg.robot_v_max)
        speed = np.linalg.norm(velocity, axis=1)
        moving = speed > 1e-12
        self.robot_heading = np.where(moving, np.arctan2(velocity[:, 1], velocity[:, 0]),
                                      self.robot_heading)
        return velocity

    def scripted_intent(self) -> np.ndarray:
        """[B, N, 2] the preferred velocity each human's scripted policy would choose now."""
        s = self.state
        return self.model.scripted_intent(s.position, s.goal, s.radius, s.v_max)

    # -- stepping ---------------------------------------------------------------------------

    def step(self, robot_action: np.ndarray, human_action: np.ndarray | None = None,
             human_given: np.ndarray | None = None) -> StepResult:
        """Advance every episode by one robot step (see the module docstring).

        Args:
            robot_action: [B, 2] float (velocity, or (v, omega) for a unicycle) or [B] int
                (discrete action index); validated by the caller's API layer.
            human_action: [B, N, 2] preferred velocities (m/s) where ``human_given``.
            human_given: [B, N] bool; None: every human is scripted.
        """
        if self.needs_reset.any():
            raise RuntimeError(f"episodes {np.flatnonzero(self.needs_reset).tolist()} are "
                               "over or never started: call reset() first")
        cfg = self.config
        s = self.state
        u = self.robot_velocity(robot_action)
        self.robot.velocity[:] = u
        start_robot = self.robot.position.copy()
        lookahead = cfg.reward_mode == "lookahead"
        if lookahead:
            ahead = lookahead_min_distance(start_robot, u, s.position, s.velocity, s.radius,
                                           self.robot.radius, cfg.robot_step)
        drive = self._drive_for(human_action, human_given)
        goal_distance = np.linalg.norm(s.goal - s.position, axis=-1)
        if all(o is self.obstacles[0] for o in self.obstacles) or self.batch_size == 1:
            min_dist = self.model.advance(s, cfg.substeps, cfg.human_dt, self.obstacles[0],
                                          drive=drive, robot=self.robot)
        else:  # per-episode obstacles (CCSO): step the episodes one by one
            min_dist = np.concatenate([
                self.model.advance(_slot(s, b), cfg.substeps, cfg.human_dt, self.obstacles[b],
                                   drive=_slot_drive(drive, b), robot=_slot_robot(self.robot, b))
                for b in range(self.batch_size)])
        hit_obstacle = self._robot_obstacle_collision(start_robot, self.robot.position)
        human_reward = self._human_rewards(human_given, goal_distance)
        for b in range(self.batch_size):
            layout = self.layouts[b]
            moved = self.scenario.update(layout, s.position[b], s.velocity[b], self.rngs[b])
            s.goal[b] = layout.goal
            if moved.any():
                _reset_agents(s, b, moved)
        time_before = self.time.copy()
        self.time += cfg.robot_step
        self.steps += 1
        if lookahead:
            end = start_robot + u * cfg.robot_step
            reached = np.linalg.norm(end - self.robot_goal, axis=1) < self.robot.radius
            timed_out = time_before >= cfg.time_limit - 1.0 - 1e-9
            distance = ahead
        else:
            reached = np.linalg.norm(self.robot.position - self.robot_goal, axis=1) \
                < self.robot.radius
            timed_out = self.time >= cfg.time_limit - 1e-9
            distance = min_dist
        collided = (distance < 0) | hit_obstacle
        reward, outcome = step_reward(
            distance, reached, timed_out, collided, success_reward=cfg.success_reward,
            collision_penalty=cfg.collision_penalty, discomfort_dist=cfg.discomfort_dist,
            discomfort_factor=cfg.discomfort_factor, robot_step=cfg.robot_step,
            timeout_overrides=lookahead)
        if not lookahead:
            # a collision ends the episode even when it is also the last step
            outcome = np.where((outcome == NONE) & collided, COLLISION, outcome)
        self.discounted_return += cfg.discount ** (self.steps - 1) * reward
        terminated = (outcome != NONE) & (outcome != TIMEOUT)
        truncated = outcome == TIMEOUT
        self.needs_reset |= terminated | truncated
        if self.record:
            self._record_step(reward, min_dist, outcome)
        return StepResult(reward=reward, terminated=terminated, truncated=truncated,
                          outcome=outcome, min_distance=min_dist, human_reward=human_reward)

    def _drive_for(self, human_action: np.ndarray | None,
                   human_given: np.ndarray | None) -> Drive | None:
        if human_action is None or human_given is None or not human_given.any():
            return None
        intent = self.scripted_intent()
        pref = clip_norm(human_action.astype(np.float64), self.state.v_max[..., None])
        matches = np.linalg.norm(pref - intent, axis=-1) <= SCRIPTED_MATCH_TOL
        given = human_given & ~matches
        if not given.any():
            return None
        self._drive.pref_velocity[:] = pref
        self._drive.given[:] = given
        return self._drive

    def _human_rewards(self, given: np.ndarray | None, goal_distance: np.ndarray) -> np.ndarray:
        """[B, N] rewards of externally driven humans (0 for scripted ones).

        An externally driven human (an action was passed for it, or it is listed in
        ``external_humans``) gets its progress toward its goal this step (m), minus 0.25
        when it overlaps another human or the visible robot at the end of the step.
        """
        mask = np.broadcast_to(self.external, (self.batch_size, self.n_humans)).copy()
        if given is not None:
            mask |= given
        if not mask.any():
            return np.zeros((self.batch_size, self.n_humans))
        s = self.state
        progress = goal_distance - np.linalg.norm(s.goal - s.position, axis=-1)
        gap = np.linalg.norm(s.position[:, :, None] - s.position[:, None], axis=-1)
        gap -= s.radius[:, :, None] + s.radius[:, None]
        gap[:, np.arange(self.n_humans), np.arange(self.n_humans)] = np.inf
        overlap = (gap < 0).any(axis=2)
        robot_gap = np.linalg.norm(s.position - self.robot.position[:, None], axis=-1) \
            - s.radius - self.robot.radius[:, None]
        overlap |= (robot_gap < 0) & self.robot.visible[:, None]
        return np.where(mask, progress - 0.25 * overlap, 0.0)

    def _robot_obstacle_collision(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """[B] whether the robot's straight path this step touched a static obstacle."""
        hit = np.zeros(self.batch_size, dtype=bool)
        for b, packed in enumerate(self.obstacles):
            if len(packed) == 0:
                continue
            r = self.robot.radius[b]
            if packed.circles.shape[0]:
                d = _segment_point_distance(start[b], end[b], packed.circles[:, :2])
                hit[b] |= bool(np.any(d < packed.circles[:, 2] + r))
            if packed.edges.shape[0]:
                d = _segment_segment_distance(start[b], end[b], packed.edges)
                hit[b] |= bool(np.any(d < r))
        return hit

    # -- recording --------------------------------------------------------------------------

    def _record_step(self, reward: np.ndarray, min_dist: np.ndarray, outcome: np.ndarray) -> None:
        for b in range(self.batch_size):
            rec = self._records[b]
            if rec is None:
                continue
            rec["robot_position"].append(self.robot.position[b].copy())
            rec["robot_velocity"].append(self.robot.velocity[b].copy())
            rec["human_position"].append(self.state.position[b].copy())
            rec["human_velocity"].append(self.state.velocity[b].copy())
            rec["rewards"].append(float(reward[b]))
            rec["min_step_distance"].append(float(min_dist[b]))
            if outcome[b] != NONE:
                layout = self.layouts[b]
                self.finished_records[b] = EpisodeRecord(
                    dt=self.config.robot_step,
                    robot_position=np.stack(rec["robot_position"]),
                    robot_velocity=np.stack(rec["robot_velocity"]),
                    human_position=np.stack(rec["human_position"]),
                    human_radius=layout.radius.copy(),
                    robot_radius=float(self.robot.radius[b]),
                    robot_start=self.robot_start[b].copy(),
                    robot_goal=self.robot_goal[b].copy(),
                    rewards=np.asarray(rec["rewards"]),
                    min_step_distance=np.asarray(rec["min_step_distance"]),
                    outcome=OUTCOME_NAMES[int(outcome[b])],
                )
                self._records[b] = None

    # -- observations -----------------------------------------------------------------------

    def robot_observation(self, noisy: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(robot [B, 9] per ROBOT_FEATURES, humans [B, N, 7] per AGENT_FEATURES).

        With ``noisy`` the humans' positions and velocities relative to the robot carry the
        configured Gaussian noise (see :mod:`socialzoo.envs.noise`).
        """
        cfg = self.config
        s = self.state
        robot = np.concatenate([
            self.robot.position, self.robot.velocity, self.robot_goal,
            self.robot.radius[:, None], np.full((self.batch_size, 1), cfg.robot_v_max),
            self.robot_heading[:, None]], axis=1)
        position, velocity = s.position, s.velocity
        if noisy and cfg.noise > 0 and self.n_humans:
            position, velocity = noisy_relative(self.noise_rngs, self.robot.position,
                                                self.robot.velocity, position, velocity,
                                                cfg.noise)
        humans = np.concatenate([position, velocity, s.radius[..., None], s.heading[..., None],
                                 s.angular_velocity[..., None]], axis=2)
        return robot, humans

    def human_observation(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(self [B, N, 10], robot [B, N, 6], others [B, N, N-1, 7]) for every human."""
        s = self.state
        b, n = self.batch_size, self.n_humans
        own = np.concatenate([s.position, s.velocity, s.goal, s.radius[..., None],
                              s.v_max[..., None], s.heading[..., None],
                              s.angular_velocity[..., None]], axis=2)
        visible = self.robot.visible.astype(np.float64)[:, None]
        robot = np.concatenate([self.robot.position, self.robot.velocity,
                                self.robot.radius[:, None], np.ones((b, 1))], axis=1) * visible
        robot = np.broadcast_to(robot[:, None], (b, n, 6))
        agents = np.concatenate([s.position, s.velocity, s.radius[..., None],
                                 s.heading[..., None], s.angular_velocity[..., None]], axis=2)
        others = agents[:, _others_index(n)]
        return own, robot, others


def _others_index(n: int) -> np.ndarray:
    """[N, N-1] indices of every agent but i, in increasing order."""
    if n <= 1:
        return np.zeros((n, 0), dtype=np.int64)
    grid = np.broadcast_to(np.arange(n - 1), (n, n - 1))
    return grid + (grid >= np.arange(n)[:, None])


def _slot(state: CrowdState, b: int) -> CrowdState:
    return CrowdState(**{k: v[b:b + 1] for k, v in state.__dict__.items()})


def _slot_drive(drive: Drive | None, b: int) -> Drive | None:
    return None if drive is None else Drive(drive.pref_velocity[b:b + 1], drive.given[b:b + 1])


def _slot_robot(robot: RobotState, b: int) -> RobotState:
    return RobotState(robot.position[b:b + 1], robot.velocity[b:b + 1], robot.radius[b:b + 1],
                      robot.visible[b:b + 1])


def _reset_agents(state: CrowdState, b: int, mask: np.ndarray) -> None:
    """Teleported humans restart at rest, facing their goal."""
    to_goal = state.goal[b, mask] - state.position[b, mask]
    state.velocity[b, mask] = 0.0
    state.body_velocity[b, mask] = 0.0
    state.angular_velocity[b, mask] = 0.0
    state.heading[b, mask] = np.arctan2(to_goal[:, 1], to_goal[:, 0])


def _segment_point_distance(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance (m) of each point [K, 2] to the segment ab."""
    return _points_segments_distance(points, a[None], b[None])


def _points_segments_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise distance (m) of points p [K, 2] to segments a -> b [K, 2] (broadcast)."""
    ab = b - a
    length2 = np.sum(ab * ab, axis=-1)
    s = np.sum((p - a) * ab, axis=-1) / np.where(length2 > 0, length2, 1.0)
    s = np.clip(np.where(length2 > 0, s, 0.0), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[..., None] * ab), axis=-1)


def _segment_segment_distance(a: np.ndarray, b: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Distance (m) between the segment ab and each edge row (cx, cy, dx, dy) of [E, 4]."""
    c, d = edges[:, :2], edges[:, 2:]
    dist = np.minimum.reduce([
        _points_segments_distance(c, a, b), _points_segments_distance(d, a, b),
        _points_segments_distance(a, c, d), _points_segments_distance(b, c, d),
    ])

    def side(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    crosses = (side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)
    return np.where(crosses, 0.0, dist)
