"""Single-agent Gymnasium view: the robot only, the crowd scripted.

``gymnasium.make("socialzoo/SocialNav-v0", scenario="pt", n_humans=10)`` (registered when
``socialzoo`` is imported). The observation is the robot's flat vector, as in the
ParallelEnv: its 9 own features then 7 per human and per static obstacle it sees
(:mod:`socialzoo.envs.observations`; ``observation_frame="goal"`` gives it in the robot's
goal frame, :mod:`socialzoo.envs.frames`); the action is the robot's; ``info`` carries the
same keys as the ParallelEnv's ``infos["robot"]``, the study's metrics under
``info["socialzoo"]`` at the end of an episode (so Gymnasium's ``RecordEpisodeStatistics``
and SB3's ``Monitor``, which own ``info["episode"]``, work on top).

The registered spec's ``max_episode_steps`` is the default time limit's 200 steps (the
env also truncates itself at ``time_limit``); with another ``time_limit`` or
``max_cycles``, pass ``max_episode_steps=env_config.max_steps`` to ``gymnasium.make``
(or ``-1`` to leave the truncation to the env alone).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from socialzoo.envs import spaces as sz_spaces
from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
from socialzoo.envs.frames import goal_distance, to_frame
from socialzoo.envs.infos import INFO_KEY, info_metrics
from socialzoo.envs.reward import OUTCOME_NAMES
from socialzoo.metrics import episode_metrics


class SocialNavGymEnv(gymnasium.Env):
    """The robot's view of the social-navigation task, for single-agent libraries."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, config: EnvConfig | None = None, **options: Any) -> None:
        if config is not None and options:
            raise ValueError("pass either an EnvConfig or keyword options, not both")
        self.config = config if config is not None else EnvConfig.from_kwargs(**options)
        if self.config.render_mode not in (None, "rgb_array"):
            raise ValueError("the Gymnasium view renders only render_mode='rgb_array'")
        self.render_mode = self.config.render_mode
        self.core = SocialNavCore(self.config, batch_size=1, record=True)
        self.observation_space = sz_spaces.robot_observation_space(self.config)
        self.action_space = sz_spaces.robot_action_space(self.config)
        self._dtype = np.dtype(self.config.obs_dtype)

    @property
    def n_obstacle_rows(self) -> int:
        """K, the static obstacle rows after the humans in the robot's observation
        (``split_robot_observation(obs, n_obstacles=env.n_obstacle_rows)``)."""
        return self.core.n_obstacle_rows

    def _observation(self) -> np.ndarray:
        frame = self.config.observation_frame
        robot, humans = self.core.robot_observation(
            dtype=self._dtype if frame == "world" else np.float64
        )
        flat = np.concatenate([robot[0], humans[0].ravel()])
        return flat if frame == "world" else to_frame(flat, frame, self._dtype)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and self.core.layouts[0] is None:
            seed = int(self.np_random.integers(2**31))
        self.core.reset(0, seed=seed)
        return self._observation(), {}

    def step(self, action):
        robot_action = sz_spaces.check_robot_action(self.config, action)
        core = self.core
        shaping = self.config.progress_reward
        if shaping:
            before = goal_distance(core.robot.position[0], core.robot_goal[0])
        result = core.step(robot_action[None])
        reward = float(result.reward[0])
        if shaping:
            reward += shaping * float(
                before - goal_distance(core.robot.position[0], core.robot_goal[0])
            )
        info: dict[str, Any] = {
            "outcome": OUTCOME_NAMES[int(result.outcome[0])],
            "time": float(core.time[0]),
            "min_distance": float(result.min_distance[0]),
            "discounted_return": float(core.discounted_return[0]),
        }
        if (result.terminated[0] or result.truncated[0]) and core.finished_records[0]:
            info[INFO_KEY] = info_metrics(
                episode_metrics(
                    core.finished_records[0], gamma=self.config.gamma, v_max=self.config.robot_v_max
                )
            )
        return (
            self._observation(),
            reward,
            bool(result.terminated[0]),
            bool(result.truncated[0]),
            info,
        )

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from socialzoo.render import render_frame

        core = self.core
        return render_frame(
            core.robot.position[0],
            float(core.robot.radius[0]),
            core.state.position[0],
            core.state.radius[0],
            core.robot_goal[0],
            obstacles=core.layouts[0].obstacles,
            time=float(core.time[0]),
        )
