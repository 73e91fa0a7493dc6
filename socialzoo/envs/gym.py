"""Single-agent Gymnasium view: the robot only, the crowd scripted.

``gymnasium.make("socialzoo/SocialNav-v0", scenario="pt", n_humans=10)`` (registered when
``socialzoo`` is imported). The observation is the robot's flat vector, as in the
ParallelEnv: its 9 own features then 7 per human (:mod:`socialzoo.envs.observations`);
the action is the robot's; ``info`` carries the same keys as the ParallelEnv's
``infos["robot"]``.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from socialzoo.envs import spaces as sz_spaces
from socialzoo.envs.config import EnvConfig
from socialzoo.envs.core import SocialNavCore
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

    def _observation(self) -> np.ndarray:
        robot, humans = self.core.robot_observation(dtype=self._dtype)
        return np.concatenate([robot[0], humans[0].ravel()])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None and self.core.layouts[0] is None:
            seed = int(self.np_random.integers(2**31))
        self.core.reset(0, seed=seed)
        return self._observation(), {}

    def step(self, action):
        robot_action = sz_spaces.check_robot_action(self.config, action)
        result = self.core.step(robot_action[None])
        info: dict[str, Any] = {"outcome": OUTCOME_NAMES[int(result.outcome[0])],
                                "time": float(self.core.time[0]),
                                "min_distance": float(result.min_distance[0]),
                                "discounted_return": float(self.core.discounted_return[0])}
        if (result.terminated[0] or result.truncated[0]) and self.core.finished_records[0]:
            info["episode"] = episode_metrics(self.core.finished_records[0],
                                              gamma=self.config.gamma,
                                              v_max=self.config.robot_v_max)
        return (self._observation(), float(result.reward[0]), bool(result.terminated[0]),
                bool(result.truncated[0]), info)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from socialzoo.render import render_frame

        core = self.core
        return render_frame(core.robot.position[0], float(core.robot.radius[0]),
                            core.state.position[0], core.state.radius[0], core.robot_goal[0],
                            obstacles=core.layouts[0].obstacles, time=float(core.time[0]))
