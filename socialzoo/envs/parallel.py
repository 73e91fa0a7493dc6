"""The PettingZoo ``ParallelEnv``: the robot and every human as agents.

Agents: ``"robot"`` and ``"human_0" ... "human_{n-1}"``. One ``step`` is one robot decision
(0.25 s) during which the humans are integrated at 0.01 s substeps.

* The robot's action is required (a velocity, (v, omega) for a unicycle, or one of the 81
  discrete actions).
* A human's action is its intent, the preferred velocity its motion model tracks during
  the step. Humans left out of ``actions`` are driven by their scripted policy (as in the
  reference software), so by default the crowd is scripted; pass actions for any subset
  to hand those humans to an external or learned policy. ``external_humans=[...]`` makes
  the env *require* actions for the named humans. An action equal to the scripted intent
  (:class:`socialzoo.policies.ScriptedHuman`) is tracked exactly as the scripted crowd.
* Observations are flat vectors (float32 by default): the robot's ``[9 + 7(N + K)]`` (its
  own features, each human as it sees them, then the K = ``n_obstacle_rows`` static
  obstacles it sees), a human's ``[16 + 7(N-1)]`` (its own features, the robot's, then
  every other human's); ``socialzoo.envs.split_robot_observation`` /
  ``split_human_observation`` give the structured views. The layout is in
  :mod:`socialzoo.envs.observations`.
* An episode ends for all agents at once (robot collision, goal, or time limit); humans
  never end on their own. Rewards: the robot's per :mod:`socialzoo.envs.reward`; humans get
  0 unless externally driven (progress to their goal, -0.25 per overlap).
* Humans-only mode (``robot=False``): ``possible_agents`` are the humans, no robot acts
  or is seen, every human is rewarded, and the episode ends when every human has reached
  its first goal (terminated) or at the time limit (truncated); see ``EnvConfig.robot``.
  Every human's info then holds ``arrived``, ``collided``, ``success`` (its first goal
  reached without a collision before) and ``time_to_goal`` (s, None until it arrives);
  at the end of an episode ``infos[h]["crowd"]`` holds the crowd metrics of
  :func:`socialzoo.metrics.crowd.crowd_metrics`.
* ``infos["robot"]`` holds ``outcome``, ``time``, ``min_distance`` (closest surface distance
  over the step's substeps) and ``discounted_return``; at the end of an episode also
  ``socialzoo``: the study's metrics (:func:`socialzoo.metrics.episode_metrics`; the key
  ``episode`` is left to the ecosystem's episode-statistics wrappers). In infos a metric
  undefined for the episode (NaN in the tables) is None, so seeded reruns give equal infos
  (:mod:`socialzoo.envs.infos`).
* ``state()`` (``state_space``, a Box of ``obs_dtype``): the noise-free global state for
  centralised critics, the robot's 9 own features then 10 per human (position, velocity,
  goal, radius, v_max, heading, angular velocity); the humans' alone when ``robot=False``.
* ``observation_frame`` and ``progress_reward`` (:mod:`socialzoo.envs.frames`) give the
  robot's observation in its own or its goal's frame and a shaped reward for off-the-shelf
  learners; the defaults are the study's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium.spaces import Box
from pettingzoo import ParallelEnv

from socialzoo.envs import spaces as sz_spaces
from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.frames import goal_distance, to_frame
from socialzoo.envs.infos import INFO_KEY, info_metrics
from socialzoo.envs.observations import ROBOT_SIZE
from socialzoo.envs.reward import OUTCOME_NAMES
from socialzoo.metrics import episode_metrics

if TYPE_CHECKING:
    import pygame

#: Features of each human in :meth:`SocialNavParallelEnv.state`.
STATE_HUMAN_FEATURES = ("px", "py", "vx", "vy", "gx", "gy", "radius", "v_max", "heading", "omega")


class SocialNavParallelEnv(ParallelEnv):
    """Social navigation among a simulated crowd (see the module docstring)."""

    metadata = {
        "name": "socialzoo_v0",
        "render_modes": ["rgb_array", "human"],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(self, config: EnvConfig | None = None, **options: Any) -> None:
        if config is not None and options:
            raise ValueError("pass either an EnvConfig or keyword options, not both")
        self.config = config if config is not None else EnvConfig.from_kwargs(**options)
        self.render_mode = self.config.render_mode
        self.core = SocialNavCore(self.config, batch_size=1, record=True)
        self._has_robot = bool(self.config.robot)
        self.possible_agents = (["robot"] if self._has_robot else []) + list(
            self.config.human_names
        )
        self.agents: list[str] = []
        self._human_names = self.config.human_names
        self._human_index = {name: i for i, name in enumerate(self._human_names)}
        n = self.config.n_humans
        self._human_action = np.zeros((1, n, 2))
        self._human_given = np.zeros((1, n), dtype=bool)
        # per-step dicts are copies of these templates (a dict copy is ~5x cheaper than
        # building it key by key); while an episode runs, agents == possible_agents
        self._zero_rewards = dict.fromkeys(self.possible_agents, 0.0)
        self._flags = {flag: dict.fromkeys(self.possible_agents, flag) for flag in (False, True)}
        self._dtype = np.dtype(self.config.obs_dtype)
        self._window: pygame.Surface | None = None  # the window of render_mode='human'
        robot_obs = sz_spaces.robot_observation_space(self.config)
        human_obs = sz_spaces.human_observation_space(self.config)
        robot_act = sz_spaces.robot_action_space(self.config)
        human_act = sz_spaces.human_action_space(self.config)
        self._observation_spaces = {
            a: robot_obs if a == "robot" else human_obs for a in self.possible_agents
        }
        self._action_spaces = {
            a: robot_act if a == "robot" else human_act for a in self.possible_agents
        }
        state_size = len(STATE_HUMAN_FEATURES) * n + (ROBOT_SIZE if self._has_robot else 0)
        #: The global state's space (:meth:`state`): unbounded, ``obs_dtype``.
        self.state_space = Box(-np.inf, np.inf, shape=(state_size,), dtype=self._dtype)

    # -- spaces -----------------------------------------------------------------------------

    def observation_space(self, agent: str):
        self._check_agent(agent)
        return self._observation_spaces[agent]

    def action_space(self, agent: str):
        self._check_agent(agent)
        return self._action_spaces[agent]

    def _check_agent(self, agent: str) -> None:
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; agents are {self._agents_text()}")

    def _agents_text(self) -> str:
        humans = f"'human_0' .. 'human_{self.config.n_humans - 1}'"
        return f"'robot' and {humans}" if self._has_robot else f"{humans} (robot=False)"

    # -- API --------------------------------------------------------------------------------

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.core.reset(0, seed=seed)
        self.agents = list(self.possible_agents)
        infos: dict[str, dict[str, Any]] = {agent: {} for agent in self.agents}
        return self._observations(), infos

    def step(self, actions: dict[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset() before step()")
        if not isinstance(actions, dict):
            raise ValueError(
                f"actions must be a dict agent -> action, got {type(actions).__name__}"
            )
        if not self._has_robot:
            return self._step_humans_only(actions)
        only_robot = len(actions) == 1 and "robot" in actions
        if not only_robot:
            self._check_action_agents(actions)
        robot_action = sz_spaces.check_robot_action(self.config, actions["robot"])
        human_action = human_given = None
        if not only_robot or self.config.external_humans:
            human_action, human_given = self._human_actions(actions)
        core = self.core
        shaping = self.config.progress_reward
        if shaping:
            before = goal_distance(core.robot.position[0], core.robot_goal[0])
        result = core.step(robot_action[None], human_action, human_given)
        terminated = bool(result.terminated[0])
        truncated = bool(result.truncated[0])
        done = terminated or truncated
        rewards = self._zero_rewards.copy()
        rewards["robot"] = result.reward.item()
        if shaping:
            rewards["robot"] += shaping * float(
                before - goal_distance(core.robot.position[0], core.robot_goal[0])
            )
        if result.human_reward is not core.no_human_reward:
            rewards.update(zip(self._human_names, result.human_reward[0].tolist(), strict=True))
        terminations = self._flags[terminated].copy()
        truncations = self._flags[truncated].copy()
        robot_info = {
            "outcome": OUTCOME_NAMES[result.outcome.item()],
            "time": core.time.item(),
            "min_distance": result.min_distance.item(),
            "discounted_return": core.discounted_return.item(),
        }
        if done and core.finished_records[0] is not None:
            robot_info[INFO_KEY] = info_metrics(
                episode_metrics(
                    core.finished_records[0], gamma=self.config.gamma, v_max=self.config.robot_v_max
                )
            )
        infos: dict[str, dict[str, Any]] = {agent: {} for agent in self.agents}
        infos["robot"] = robot_info
        observations = self._observations()
        if done:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _step_humans_only(self, actions: dict[str, Any]):
        """:meth:`step` in the humans-only mode (``config.robot`` False)."""
        self._check_action_agents(actions)
        human_action, human_given = self._human_actions(actions)
        core = self.core
        result = core.step(None, human_action, human_given)
        terminated = bool(result.terminated[0])
        truncated = bool(result.truncated[0])
        rewards = dict(zip(self._human_names, result.human_reward[0].tolist(), strict=True))
        terminations = dict.fromkeys(self.agents, terminated)
        truncations = dict.fromkeys(self.agents, truncated)
        arrived, collided = core.arrived[0].tolist(), core.human_collided[0].tolist()
        times = core.arrival_time[0].tolist()
        infos = {
            name: {
                "arrived": a,
                "collided": c,
                "success": a and not c,
                "time_to_goal": None if t != t else t,
            }  # None: not arrived (NaN)
            for name, a, c, t in zip(self._human_names, arrived, collided, times, strict=True)
        }
        observations = self._observations()
        if terminated or truncated:
            if core.finished_records[0] is not None:
                from socialzoo.metrics.crowd import crowd_metrics

                crowd = info_metrics(crowd_metrics(core.finished_records[0], robot=False))
                for info in infos.values():
                    info["crowd"] = crowd
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _check_action_agents(self, actions: dict[str, Any]) -> None:
        unknown = [
            a
            for a in actions
            if a not in self._human_index and (a != "robot" or not self._has_robot)
        ]
        if unknown:
            raise ValueError(
                f"actions for unknown agents {unknown}; agents are {self._agents_text()}"
            )
        if self._has_robot and "robot" not in actions:
            raise ValueError("the robot's action is required in every step")

    def _human_actions(self, actions: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """The humans' validated actions [1, N, 2] and which were given [1, N]."""
        self._human_given[:] = False
        for name, action in actions.items():
            if name == "robot":
                continue
            i = self._human_index[name]
            self._human_action[0, i] = sz_spaces.check_vector_action(name, action)
            self._human_given[0, i] = True
        missing = [
            h for h in self.config.external_humans if not self._human_given[0, self._human_index[h]]
        ]
        if missing:
            raise ValueError(f"external_humans {missing} need an action in every step")
        return self._human_action, self._human_given

    @property
    def episode_record(self):
        """The :class:`~socialzoo.metrics.EpisodeRecord` of the last finished episode."""
        return self.core.finished_records[0]

    @property
    def n_obstacle_rows(self) -> int:
        """K, the static obstacle rows after the humans in the robot's observation
        (``split_robot_observation(obs, n_obstacles=env.n_obstacle_rows)``)."""
        return self.core.n_obstacle_rows

    def _observations(self) -> dict[str, np.ndarray]:
        """Every agent's flat observation (:mod:`socialzoo.envs.observations`): rows of
        this step's new arrays (the next step writes new ones, so a caller may keep or
        modify them)."""
        frame = self.config.observation_frame
        if frame == "world":
            robot, humans = self.core.observations(dtype=self._dtype)
            robot = robot[0]
        else:  # the robot's vector transformed from float64, the humans' cast
            robot, humans = self.core.observations(dtype=np.float64)
            robot, humans = to_frame(robot[0], frame, self._dtype), humans.astype(self._dtype)
        obs: dict[str, np.ndarray] = {"robot": robot} if self._has_robot else {}
        obs.update(zip(self._human_names, humans[0], strict=True))  # row views, made in C
        return obs

    def state(self) -> np.ndarray:
        """Global state (``state_space``, ``obs_dtype``): the robot's 9 own features (world
        frame), then every human's :data:`STATE_HUMAN_FEATURES` (noise-free)."""
        s = self.core.state
        own = np.concatenate(
            [
                s.position[0],
                s.velocity[0],
                s.goal[0],
                s.radius[0][:, None],
                s.v_max[0][:, None],
                s.heading[0][:, None],
                s.angular_velocity[0][:, None],
            ],
            axis=1,
        )
        if not self._has_robot:  # humans-only mode: the humans' features alone
            return own.ravel().astype(self._dtype)
        robot, _ = self.core.robot_observation(noisy=False)
        return np.concatenate([robot[0], own.ravel()]).astype(self._dtype, copy=False)

    # -- rendering --------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            return None
        from socialzoo.render import render_frame

        core = self.core
        layout = core.layouts[0]
        frame = render_frame(
            core.robot.position[0],
            float(core.robot.radius[0]) if self._has_robot else 0.0,
            core.state.position[0],
            core.state.radius[0],
            core.robot_goal[0],
            obstacles=layout.obstacles if layout is not None else None,
            time=float(core.time[0]),
        )
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame: np.ndarray) -> None:
        try:
            import pygame
        except ImportError:
            raise ImportError(
                "render_mode='human' needs pygame: pip install 'socialzoo[render]'"
            ) from None
        if self._window is None:
            pygame.init()
            self._window = pygame.display.set_mode(frame.shape[1::-1])
            pygame.display.set_caption("socialzoo")
        surface = pygame.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self._window.blit(surface, (0, 0))
        pygame.event.pump()
        pygame.display.flip()

    def close(self) -> None:
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None
