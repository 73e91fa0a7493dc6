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
4. time advances, the reward is computed (in ``"substeps"`` mode from the substeps), and
   the scenario's rules (goal lists, respawns) run where a human is near its goal.

The robot's observation holds the humans, then (``config.robot_sees_obstacles``) one row
per static obstacle, ``n_obstacle_rows`` = K of them (see
:mod:`socialzoo.envs.observations`).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from socialzoo.envs.config import EnvConfig
from socialzoo.envs.crowd_control import (
    CrowdController,
    check_crowd_controller,
    make_crowd_controller,
)
from socialzoo.envs.human_reward import first_goal_done, human_step, weights_tuple
from socialzoo.envs.kernels import (
    agent_features,
    finish_recorded_step,
    finish_step,
    holonomic_velocity,
    human_features,
    near_goal_slots,
    observe,
    robot_features,
)
from socialzoo.envs.noise import noisy_relative
from socialzoo.envs.observations import (  # noqa: F401  (the layout, re-exported)
    AGENT_FEATURES,
    AGENT_SIZE,
    HUMAN_POSITION,
    HUMAN_RADIUS,
    HUMAN_ROBOT_FEATURES,
    HUMAN_SELF_FEATURES,
    HUMAN_VELOCITY,
    ROBOT_FEATURES,
    ROBOT_GOAL,
    ROBOT_POSITION,
    ROBOT_RADIUS,
    ROBOT_V_MAX,
    ROBOT_VELOCITY,
    human_observation_size,
    robot_observation_size,
)
from socialzoo.envs.recording import EpisodeRecorder
from socialzoo.envs.reward import (
    COLLISION,
    NONE,
    OUTCOME_NAMES,
    SUCCESS,
    TIMEOUT,
    lookahead_min_distance,
)
from socialzoo.envs.robot import clip_norm, discrete_action_set, unicycle_velocity
from socialzoo.envs.robot_obstacles import ObstacleRows, robot_obstacle_hits
from socialzoo.metrics import EpisodeRecord
from socialzoo.scenarios import Layout, make_scenario
from socialzoo.sim import (
    CrowdState,
    Drive,
    MotionModel,
    RobotState,
    advance_episodes,
    make_crowd_model,
    pack_obstacles,
)
from socialzoo.sim.libm import atan2
from socialzoo.sim.models import SteppedModel
from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.substep import thread_chunks

#: An external human action within this distance (m/s) of the scripted intent is treated
#: as scripted (covers float32 round-off of observations and actions).
SCRIPTED_MATCH_TOL = 1e-5


@dataclass(slots=True)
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

    def __init__(
        self,
        config: EnvConfig,
        batch_size: int = 1,
        record: bool = False,
        crowd: CrowdController | None = None,
    ) -> None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size!r}")
        self.config = config
        self.batch_size = batch_size
        self.n_humans = config.n_humans
        self.record = record
        self.scenario = make_scenario(config.scenario, **config.scenario_params)
        self.model = make_crowd_model(config.human_model, config.human_model_params)
        b, n = batch_size, config.n_humans
        self.rngs = [np.random.default_rng() for _ in range(b)]
        # observation noise has its own streams so the crowd is the same with or without it;
        # the look-ahead's observed predictions (observed_prediction) have theirs
        self.noise_rngs = [np.random.default_rng() for _ in range(b)]
        self.prediction_noise_rngs = [np.random.default_rng() for _ in range(b)]
        self.layouts: list[Layout | None] = [None] * b
        self.obstacles: list[PackedObstacles] = [pack_obstacles(None)] * b
        self.state = CrowdState(
            position=np.zeros((b, n, 2)),
            velocity=np.zeros((b, n, 2)),
            heading=np.zeros((b, n)),
            angular_velocity=np.zeros((b, n)),
            body_velocity=np.zeros((b, n, 2)),
            goal=np.zeros((b, n, 2)),
            radius=np.full((b, n), 0.3),
            v_max=np.ones((b, n)),
        )
        self.robot = RobotState(
            position=np.zeros((b, 2)),
            velocity=np.zeros((b, 2)),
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
        self._any_external = bool(self.external.any())
        #: the (read-only) human rewards of a step where no human is driven from outside
        self.no_human_reward = np.zeros((b, n))
        self.no_human_reward.setflags(write=False)
        self._no_obstacle_hit = np.zeros(b, dtype=bool)
        self._trigger = np.full((b, n), -np.inf)  # see Scenario.trigger_distance
        self._near = np.zeros(b, dtype=np.int64)  # episodes where the rules may act
        self._has_obstacles = np.zeros(b, dtype=bool)  # episodes with static obstacles
        self._any_obstacles = False
        self._lookahead = config.reward_mode == "lookahead"
        self._substeps = config.substeps
        self._finish_args = (  # the constant arguments of kernels.finish_step
            self._lookahead,
            config.robot_step,
            config.time_limit,
            config.success_reward,
            config.collision_penalty,
            config.discomfort_dist,
            config.discomfort_factor,
            config.discount,
        )
        # the scripted crowd's substeps as one prepared model stepper (see _scripted_substeps)
        self._stepped = isinstance(self.model, SteppedModel)
        self._stepper: tuple[Callable[[], None], np.ndarray] | None = None
        self._stepper_key: tuple = ()
        #: the episodes' records (``record``); B = 1: the step's bookkeeping and its record
        #: are one kernel call (kernels.finish_recorded_step) on the recorder's buffers
        self.recorder = (
            EpisodeRecorder(b, n, config.max_steps, config.robot_step, fused=b == 1)
            if record
            else None
        )
        #: K, the static obstacles the robot sees: rows n .. n + K - 1 of its neighbours
        self.n_obstacle_rows = config.n_obstacle_rows
        k = self.n_obstacle_rows
        self._sees_obstacles = bool(config.robot) and config.robot_sees_obstacles
        # the obstacle rows of every episode [B, K, 7]: discs set at reset, the closest
        # boundary points of polygons/segments (episode -> (edges, row of each edge))
        # refreshed for the robot's position whenever an observation is made
        self._obstacle_rows = ObstacleRows(b, k)
        self._obs_shapes = ((b, robot_observation_size(n, k)), (b, n, human_observation_size(n)))
        # humans-only mode (config.robot False) and the per-human bookkeeping of
        # socialzoo.envs.human_reward (kept on every step whose human rewards are computed,
        # and always in the humans-only mode)
        self.robot_present = bool(config.robot)
        self.first_goal = np.zeros((b, n, 2))
        self.arrived = np.zeros((b, n), dtype=bool)
        self.arrival_time = np.full((b, n), np.nan)
        self.human_collided = np.zeros((b, n), dtype=bool)
        self._human_weights = weights_tuple(config.human_reward)
        self._all_humans = np.ones((b, n), dtype=bool)
        self._no_robot_seen = np.zeros(b, dtype=bool)
        #: the crowd controller driving config.learned_mask's humans (None: all scripted)
        self.learned: CrowdController | None = None
        self._learned_mask = np.array(config.learned_mask, dtype=bool).reshape(n)
        if crowd is not None and config.human_policy == "scripted":
            raise ValueError(
                "a crowd controller was given but human_policy is 'scripted': "
                "use human_policy='learned' (learned_humans names its humans)"
            )
        if config.human_policy != "scripted":
            self.learned = (
                check_crowd_controller(crowd)
                if crowd is not None
                else make_crowd_controller(config)
            )
            self._learned_action = np.zeros((b, n, 2))
            self._learned_given = np.zeros((b, n), dtype=bool)

    # -- episodes ---------------------------------------------------------------------------

    def reset(self, index: int, seed: int | None = None) -> Layout:
        """Start a new episode in slot ``index``; ``seed`` (an integer >= 0) restarts that
        slot's stream."""
        if seed is not None and (
            isinstance(seed, bool | np.bool_) or not isinstance(seed, numbers.Integral) or seed < 0
        ):
            raise ValueError(f"seed must be an integer >= 0 or None, got {seed!r}")
        if seed is not None:
            self.rngs[index] = np.random.default_rng(seed)
        layout = self.scenario.sample(
            self.n_humans, self.rngs[index], randomize_attributes=self.config.randomize_attributes
        )
        self.layouts[index] = layout
        self._trigger[index] = self.scenario.trigger_distance(layout)
        noise_seed = int(self.rngs[index].integers(2**63))
        self.noise_rngs[index] = np.random.default_rng(noise_seed)
        self.prediction_noise_rngs[index] = np.random.default_rng([noise_seed, 1])
        self.obstacles[index] = pack_obstacles(layout.obstacles)
        self._has_obstacles[index] = len(self.obstacles[index]) > 0
        self._any_obstacles = bool(self._has_obstacles.any())
        if self._sees_obstacles:
            self._obstacle_rows.set(index, self.obstacles[index], self.config.scenario)
        s = self.state
        s.position[index] = layout.position
        s.velocity[index] = 0.0
        s.body_velocity[index] = 0.0
        s.angular_velocity[index] = 0.0
        s.goal[index] = layout.goal
        self.first_goal[index] = layout.goal
        self.arrived[index] = layout.static  # static humans (RC) have nowhere to go
        self.arrival_time[index] = np.nan
        self.human_collided[index] = False
        s.radius[index] = layout.radius
        s.v_max[index] = layout.v_max
        to_goal = layout.goal - layout.position
        s.heading[index] = atan2(to_goal[:, 1], to_goal[:, 0])
        self.robot.position[index] = layout.robot_start
        self.robot.velocity[index] = 0.0
        self.robot.radius[index] = layout.robot_radius
        self.robot_start[index] = layout.robot_start
        self.robot_goal[index] = layout.robot_goal
        direction = layout.robot_goal - layout.robot_start
        self.robot_heading[index] = atan2(direction[1], direction[0])
        self.time[index] = 0.0
        self.steps[index] = 0
        self.discounted_return[index] = 0.0
        self.needs_reset[index] = False
        if self.recorder is not None:
            self.recorder.start(index, layout, layout.robot_radius)
        return layout

    @property
    def finished_records(self) -> list[EpisodeRecord | None]:
        """Each slot's last finished episode as an EpisodeRecord (``record=True``; None
        while one runs, and without recording)."""
        if self.recorder is None:
            return [None] * self.batch_size
        return self.recorder.finished

    # -- actions ----------------------------------------------------------------------------

    def robot_velocity(self, action: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Velocities [B, 2] (m/s) held over the step for robot actions ([B, 2] or [B]),
        written into ``out`` when given (else a new array)."""
        cfg = self.config
        if out is None:
            out = np.empty((self.batch_size, 2))
        if cfg.robot_kinematics == "unicycle":
            out[:], self.robot_heading = unicycle_velocity(
                self.robot_heading, action, cfg.robot_v_max, cfg.robot_omega_max, cfg.robot_step
            )
            return out
        if cfg.action_type == "discrete":
            velocity = self.action_set[action.astype(np.int64)]
        else:
            velocity = action
        holonomic_velocity(velocity, cfg.robot_v_max, self.robot_heading, out)
        return out

    def scripted_intent(self) -> np.ndarray:
        """[B, N, 2] the preferred velocity each human's scripted policy would choose now."""
        s = self.state
        return self.model.scripted_intent(s.position, s.goal, s.radius, s.v_max)

    # -- stepping ---------------------------------------------------------------------------

    def step(
        self,
        robot_action: np.ndarray | None,
        human_action: np.ndarray | None = None,
        human_given: np.ndarray | None = None,
    ) -> StepResult:
        """Advance every episode by one robot step (see the module docstring).

        Args:
            robot_action: [B, 2] float (velocity, or (v, omega) for a unicycle) or [B] int
                (discrete action index); validated by the caller's API layer. None only
                without a robot (``config.robot`` False).
            human_action: [B, N, 2] preferred velocities (m/s) where ``human_given``.
            human_given: [B, N] bool; None: every human is scripted.
        """
        if np.count_nonzero(self.needs_reset):
            raise RuntimeError(
                f"episodes {np.flatnonzero(self.needs_reset).tolist()} are "
                "over or never started: call reset() first"
            )
        if self.learned is not None:
            human_action, human_given = self._learned_actions(human_action, human_given)
        if not self.robot_present:
            return self._step_humans_only(human_action, human_given)
        assert robot_action is not None  # every view passes one when there is a robot
        cfg = self.config
        s, robot = self.state, self.robot
        u = self.robot_velocity(robot_action, out=robot.velocity)
        lookahead = self._lookahead
        start_robot = robot.position.copy() if lookahead or self._any_obstacles else None
        if lookahead:
            assert start_robot is not None  # copied above in lookahead mode
            ahead = lookahead_min_distance(
                start_robot, u, s.position, s.velocity, s.radius, robot.radius, cfg.robot_step
            )
        drive = self._drive_for(human_action, human_given)
        rewarded = self._externally_driven(human_given)
        if rewarded is not None:
            goal_distance = np.linalg.norm(s.goal - s.position, axis=-1)
            velocity_before = s.velocity.copy()
        min_dist = self._advance_humans(drive)
        hit_obstacle: np.ndarray | None
        if not self._any_obstacles:
            hit_obstacle = self._no_obstacle_hit
        else:
            assert start_robot is not None  # copied above where there are obstacles
            hit_obstacle = robot_obstacle_hits(
                self.obstacles, start_robot, robot.position, robot.radius
            )
        if rewarded is None:
            human_reward = self.no_human_reward
        else:
            human_reward = self._human_rewards(
                rewarded, goal_distance, velocity_before, self.time + cfg.robot_step
            )
        end = start_robot + u * cfg.robot_step if lookahead else robot.position
        b = self.batch_size
        reward, outcome = np.empty(b), np.empty(b, dtype=np.int64)
        terminated, truncated = np.empty(b, dtype=bool), np.empty(b, dtype=bool)
        distance = ahead if lookahead else min_dist
        buffers = self.recorder.buffers if self.recorder is not None else None
        bookkeeping = (
            end,
            self.robot_goal,
            robot.radius,
            distance,
            hit_obstacle,
            self.time,
            self.steps,
            self.discounted_return,
            self.needs_reset,
            reward,
            outcome,
            terminated,
            truncated,
            s.position,
            s.goal,
            self._trigger,
            self._near,
            *self._finish_args,
        )
        if buffers is not None:  # one recorded episode: bookkeeping and record in one call
            near = finish_recorded_step(
                *bookkeeping, robot.position, robot.velocity, min_dist, *buffers
            )
            if near:
                self._apply_scenario_rules(self._near[:near])
                buffers[2][self.steps[0]] = s.position[0]  # the humans after the rules
            if outcome[0] != NONE:
                self._finish_record(0, int(self.steps[0]), outcome[0], distance, hit_obstacle)
        else:
            near = finish_step(*bookkeeping)
            if near:
                self._apply_scenario_rules(self._near[:near])
            if self.recorder is not None:
                self._record_step(reward, min_dist, outcome, distance, hit_obstacle)
        return StepResult(reward, terminated, truncated, outcome, min_dist, human_reward)

    def _advance_humans(self, drive: Drive | None) -> np.ndarray:
        """Run one robot step's substeps (humans and robot); [B] closest surface distance."""
        cfg = self.config
        robot = self.robot if self.robot_present else None
        if drive is None and self._stepped and self._shared_obstacles():
            return self._scripted_substeps(robot)
        return advance_episodes(
            self.model,
            self.state,
            self._substeps,
            cfg.human_dt,
            self.obstacles,
            drive=drive,
            robot=robot,
        )

    def predict_humans(
        self, model: MotionModel, n_substeps: int, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The humans' (position [B, N, 2] m, velocity [B, N, 2] m/s) after ``n_substeps``
        substeps of ``dt`` seconds of ``model`` (a separate instance), run on a copy of the
        crowd; a visible robot keeps its current velocity. The env is left unchanged."""
        state = self.state.copy()
        robot = self.robot.copy() if self.robot.visible.any() else None
        advance_episodes(model, state, n_substeps, dt, self.obstacles, robot=robot)
        return state.position, state.velocity

    def _scripted_substeps(self, robot: RobotState | None) -> np.ndarray:
        """:meth:`_advance_humans` of a scripted crowd through the model's prepared
        :meth:`~socialzoo.sim.models.MotionModel.stepper`, built once per obstacle set
        (the state and robot arrays are updated in place, so it stays valid) instead of
        re-preparing the kernel's arguments every step; same result as ``advance``."""
        obstacles, chunks = self.obstacles[0], thread_chunks(self.batch_size)
        key = self._stepper_key
        if (
            not key
            or key[0] is not self.state
            or key[1] is not robot
            or key[2] is not obstacles
            or key[3] != chunks
        ):
            self._stepper = self.model.stepper(
                self.state, self._substeps, self.config.human_dt, obstacles, None, robot
            )
            self._stepper_key = (self.state, robot, obstacles, chunks)
        assert self._stepper is not None  # built with its key
        run, min_dist = self._stepper
        min_dist.fill(np.inf)
        run()
        return min_dist.copy()

    def _step_humans_only(
        self, human_action: np.ndarray | None, human_given: np.ndarray | None
    ) -> StepResult:
        """:meth:`step` without a robot (``config.robot`` False): every human is rewarded,
        the episode terminates when every human has reached its first goal (outcome
        "success") and is truncated at the time limit ("timeout")."""
        cfg = self.config
        s = self.state
        drive = self._drive_for(human_action, human_given)
        goal_distance = np.linalg.norm(s.goal - s.position, axis=-1)
        velocity_before = s.velocity.copy()
        min_dist = self._advance_humans(drive)
        self.time += cfg.robot_step
        self.steps += 1
        human_reward = self._human_rewards(
            self._all_humans, goal_distance, velocity_before, self.time
        )
        terminated = first_goal_done(self.arrived)
        truncated = (self.time >= cfg.time_limit - 1e-9) & ~terminated
        outcome = np.where(terminated, SUCCESS, np.where(truncated, TIMEOUT, NONE))
        self.needs_reset |= terminated | truncated
        reward = np.zeros(self.batch_size)
        near = near_goal_slots(s.position, s.goal, self._trigger, self._near)
        if near:
            self._apply_scenario_rules(self._near[:near])
        if self.recorder is not None:
            self._record_step(reward, min_dist, outcome)
        return StepResult(
            reward=reward,
            terminated=terminated,
            truncated=truncated,
            outcome=outcome,
            min_distance=min_dist,
            human_reward=human_reward,
        )

    def _learned_actions(
        self, human_action: np.ndarray | None, human_given: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The given actions completed with the learned crowd's intents for its humans
        that have no given action (given actions win)."""
        learned = self.learned
        assert learned is not None  # step() calls this only with a crowd controller
        own, seen_robot, others = self.human_observation(dtype=np.float32)
        intent = learned.intent(own, seen_robot, others)
        drive = (
            self._learned_mask[None]
            if human_given is None
            else self._learned_mask[None] & ~human_given
        )
        action, given = self._learned_action, self._learned_given
        if human_given is None:
            action[:] = 0.0
            given[:] = False
        else:
            action[:] = human_action
            given[:] = human_given
        np.copyto(action, intent, where=drive[..., None])
        given |= drive
        return action, given

    def _apply_scenario_rules(self, slots: np.ndarray) -> None:
        """The scenario's rules (goal lists, respawns) in episodes ``slots``, those where a
        human is near its goal."""
        s = self.state
        for b in slots:
            layout = self.layouts[b]
            assert layout is not None  # the episode was reset
            moved = self.scenario.update(layout, s.position[b], s.velocity[b], self.rngs[b])
            s.goal[b] = layout.goal
            if np.count_nonzero(moved):
                s.reset_agents(b, moved)

    def _shared_obstacles(self) -> bool:
        """Whether one obstacle set serves every episode (one batched kernel call)."""
        if self.batch_size == 1 or not self._any_obstacles:
            return True
        first = self.obstacles[0]
        return all(o is first for o in self.obstacles)

    def _drive_for(
        self, human_action: np.ndarray | None, human_given: np.ndarray | None
    ) -> Drive | None:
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

    def _externally_driven(self, given: np.ndarray | None) -> np.ndarray | None:
        """[B, N] mask of humans driven from outside this step, or None if there are none."""
        if given is None or not given.any():
            if not self._any_external:
                return None
            return np.broadcast_to(self.external, (self.batch_size, self.n_humans))
        return given | self.external

    def _human_rewards(
        self,
        mask: np.ndarray,
        goal_distance: np.ndarray,
        velocity_before: np.ndarray,
        time_after: np.ndarray,
    ) -> np.ndarray:
        """[B, N] rewards of the humans in ``mask`` (0 for the others), per
        :mod:`socialzoo.envs.human_reward` with ``config.human_reward``'s weights, and the
        per-human bookkeeping (``arrived``, ``arrival_time``, ``human_collided``).

        With the default weights an externally driven human (an action was passed for it,
        or it is listed in ``external_humans``) gets its progress toward its goal this step
        (m), minus 0.25 when it overlaps another human or the visible robot at the end of
        the step.
        """
        s, robot = self.state, self.robot
        reward = np.empty((self.batch_size, self.n_humans))
        seen = robot.visible if self.robot_present else self._no_robot_seen
        human_step(
            s.position,
            s.velocity,
            velocity_before,
            goal_distance,
            s.goal,
            self.first_goal,
            s.radius,
            robot.position,
            robot.radius,
            seen,
            np.ascontiguousarray(mask),
            time_after,
            self.arrived,
            self.arrival_time,
            self.human_collided,
            *self._human_weights,
            self.config.robot_step,
            reward,
        )
        return reward

    # -- recording --------------------------------------------------------------------------

    def _record_step(
        self,
        reward: np.ndarray,
        min_dist: np.ndarray,
        outcome: np.ndarray,
        distance: np.ndarray | None = None,
        hit_obstacle: np.ndarray | None = None,
    ) -> None:
        """The recorder's rows of the step just taken; the episodes it ended finished."""
        assert self.recorder is not None  # called only when recording
        self.recorder.step(
            self.steps,
            self.robot.position,
            self.robot.velocity,
            self.state.position,
            reward,
            min_dist,
        )
        for b in np.flatnonzero(outcome != NONE):
            self._finish_record(int(b), int(self.steps[b]), outcome[b], distance, hit_obstacle)

    def _finish_record(
        self,
        b: int,
        k: int,
        outcome: int,
        distance: np.ndarray | None = None,
        hit_obstacle: np.ndarray | None = None,
    ) -> None:
        """Episode ``b`` ended after step ``k``: its record is finished. A collision names
        what was hit: a human (the step's ``distance`` [B] < 0) and/or a static obstacle
        (``hit_obstacle`` [B])."""
        assert self.recorder is not None  # called only when recording
        collided_with: tuple[str, ...] = ()
        if outcome == COLLISION and distance is not None:
            assert hit_obstacle is not None  # step() passes both (humans-only mode neither)
            collided_with = tuple(
                kind
                for kind, hit in (("human", distance[b] < 0.0), ("obstacle", bool(hit_obstacle[b])))
                if hit
            )
        self.recorder.finish(b, k, OUTCOME_NAMES[int(outcome)], collided_with)

    # -- observations -----------------------------------------------------------------------

    def obstacle_observation(self, dtype=np.float64) -> np.ndarray:
        """The K obstacle rows [B, K, 7] of the robot's observation (AGENT_FEATURES: a disc's
        centre and radius, a polygon's or segment's boundary point closest to the robot
        with radius 0; velocity, heading and omega 0), a new array; K = 0 when the robot
        does not see obstacles."""
        return self._obstacle_rows.current(self.robot.position).astype(dtype, copy=True)

    def robot_observation(
        self, noisy: bool = True, dtype=np.float64
    ) -> tuple[np.ndarray, np.ndarray]:
        """(robot [B, 9] per ROBOT_FEATURES, neighbours [B, N + K, 7] per AGENT_FEATURES: the
        humans, then the K = ``n_obstacle_rows`` static obstacles), new arrays.

        With ``noisy`` the humans' positions and velocities relative to the robot carry the
        configured Gaussian noise (see :mod:`socialzoo.envs.noise`); obstacle rows never do.
        """
        cfg = self.config
        s = self.state
        b, n, k = self.batch_size, self.n_humans, self.n_obstacle_rows
        robot = np.empty((b, len(ROBOT_FEATURES)), dtype=dtype)
        robot_features(
            self.robot.position,
            self.robot.velocity,
            self.robot_goal,
            self.robot.radius,
            float(cfg.robot_v_max),
            self.robot_heading,
            robot,
        )
        position, velocity = s.position, s.velocity
        if noisy and cfg.noise > 0 and n:
            position, velocity = noisy_relative(
                self.noise_rngs,
                self.robot.position,
                self.robot.velocity,
                position,
                velocity,
                cfg.noise,
            )
        humans = np.empty((b, n + k, AGENT_SIZE), dtype=dtype)
        agent_features(
            position,
            velocity,
            s.radius,
            s.heading,
            s.angular_velocity,
            humans.reshape(b, (n + k) * AGENT_SIZE)[:, : n * AGENT_SIZE],
        )
        if k:
            humans[:, n:] = self._obstacle_rows.current(self.robot.position)
        return robot, humans

    def observed_prediction(
        self, position: np.ndarray, velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Predicted human states (position, velocity [B, N, 2], m and m/s, e.g. from
        :meth:`predict_humans`) as the robot would observe them: with the configured
        measurement noise relative to the robot's current state, drawn from each slot's own
        look-ahead stream (so the env's observations and the crowd are unchanged). Without
        noise, the states themselves."""
        if self.config.noise <= 0 or not self.n_humans:
            return position, velocity
        return noisy_relative(
            self.prediction_noise_rngs,
            self.robot.position,
            self.robot.velocity,
            position,
            velocity,
            self.config.noise,
        )

    def observations(self, dtype=np.float64) -> tuple[np.ndarray, np.ndarray]:
        """Every agent's flat observation (:mod:`socialzoo.envs.observations`) in one kernel
        call: (robot [B, 9 + 7(N + K)] with the configured noise on the humans, humans
        [B, N, 16 + 7(N-1)]), new arrays."""
        cfg = self.config
        s, r = self.state, self.robot
        position, velocity = s.position, s.velocity
        if cfg.noise > 0 and self.n_humans:
            position, velocity = noisy_relative(
                self.noise_rngs, r.position, r.velocity, position, velocity, cfg.noise
            )
        robot = np.empty(self._obs_shapes[0], dtype=dtype)
        humans = np.empty(self._obs_shapes[1], dtype=dtype)
        observe(
            r.position,
            r.velocity,
            self.robot_goal,
            r.radius,
            float(cfg.robot_v_max),
            self.robot_heading,
            r.visible,
            position,
            velocity,
            s.position,
            s.velocity,
            s.goal,
            s.radius,
            s.v_max,
            s.heading,
            s.angular_velocity,
            self._obstacle_rows.current(self.robot.position),
            robot,
            humans,
        )
        return robot, humans

    def human_observation(self, dtype=np.float64) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(self [B, N, 10], robot [B, N, 6], others [B, N, N-1, 7]) for every human."""
        s = self.state
        b, n = self.batch_size, self.n_humans
        own = np.empty((b, n, len(HUMAN_SELF_FEATURES)), dtype=dtype)
        seen_robot = np.empty((b, n, len(HUMAN_ROBOT_FEATURES)), dtype=dtype)
        others = np.empty((b, n, max(n - 1, 0), len(AGENT_FEATURES)), dtype=dtype)
        human_features(
            s.position,
            s.velocity,
            s.goal,
            s.radius,
            s.v_max,
            s.heading,
            s.angular_velocity,
            self.robot.position,
            self.robot.velocity,
            self.robot.radius,
            self.robot.visible,
            own,
            seen_robot,
            others.reshape(b, n, others.shape[2] * len(AGENT_FEATURES)),
        )
        return own, seen_robot, others


def check_layouts(config: EnvConfig, seeds: Iterable[int], what: str = "episode") -> None:
    """Place the crowd of every episode seed in ``seeds`` as :meth:`SocialNavCore.reset`
    would; ValueError naming the first seed whose crowd does not fit (so that runs fail
    before any work, not at the episode that meets it)."""
    scenario = make_scenario(config.scenario, **config.scenario_params)
    for seed in seeds:
        try:
            scenario.sample(
                config.n_humans,
                np.random.default_rng(seed),
                randomize_attributes=config.randomize_attributes,
            )
        except ValueError as exc:
            raise ValueError(f"{what} seed {seed}: {exc}") from None
