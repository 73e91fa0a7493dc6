"""Recording a core's episodes: the trajectories of B episodes as they run, each an
:class:`~socialzoo.metrics.EpisodeRecord` once it ends.

Row k of a record holds the robot and human positions and the robot velocity after step k
(row 0: the reset); the step's reward and closest robot-human distance go to row k - 1.
With one episode (B = 1) the core writes a step's row inside its bookkeeping kernel
(:func:`socialzoo.envs.kernels.finish_recorded_step`) into :attr:`EpisodeRecorder.buffers`;
with more, :meth:`EpisodeRecorder.step` writes the rows after the bookkeeping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from socialzoo.envs.kernels import record_step
from socialzoo.metrics import EpisodeRecord
from socialzoo.scenarios import Layout

#: The trajectory buffers of a record, in the order the kernels take them.
BUFFERS = ("robot_position", "robot_velocity", "human_position", "rewards", "min_step_distance")


@dataclass
class _Episode:
    """One running episode's buffers and what its record keeps from the reset."""

    buffers: tuple[np.ndarray, ...]
    layout: Layout
    robot_radius: float
    human_goal: np.ndarray  # the first goals (the scenario's rules may move layout.goal)


class EpisodeRecorder:
    """The records of B episodes of ``n_humans`` humans, ``max_steps`` robot steps of
    ``dt`` s at most.

    Args:
        fused: one episode (B = 1) whose rows the core's bookkeeping kernel writes into
            :attr:`buffers` (``None`` while no episode is recorded); settable (off: the
            core writes the rows through :meth:`step`).
    """

    def __init__(
        self, batch_size: int, n_humans: int, max_steps: int, dt: float, fused: bool = False
    ) -> None:
        if fused and batch_size != 1:
            raise ValueError(f"a fused recorder records one episode, got batch_size {batch_size}")
        self.n_humans, self.max_steps, self.dt = n_humans, max_steps, dt
        self.fused = fused
        self._running: list[_Episode | None] = [None] * batch_size
        #: the record of each slot's last finished episode (None while one runs)
        self.finished: list[EpisodeRecord | None] = [None] * batch_size
        #: the fused episode's buffers (:data:`BUFFERS`), None when none runs
        self.buffers: tuple[np.ndarray, ...] | None = None

    def start(self, index: int, layout: Layout, robot_radius: float) -> None:
        """Slot ``index`` starts an episode at ``layout`` (row 0: the reset)."""
        t = self.max_steps + 1
        buffers = (
            np.empty((t, 2)),
            np.empty((t, 2)),
            np.empty((t, self.n_humans, 2)),
            np.empty(t - 1),
            np.empty(t - 1),
        )
        buffers[0][0] = layout.robot_start
        buffers[1][0] = 0.0
        buffers[2][0] = layout.position
        self._running[index] = _Episode(
            buffers, layout, float(robot_radius), np.array(layout.goal, dtype=float)
        )
        self.finished[index] = None
        if self.fused:
            self.buffers = buffers

    def step(
        self,
        steps: np.ndarray,
        robot_position: np.ndarray,
        robot_velocity: np.ndarray,
        human_position: np.ndarray,
        reward: np.ndarray,
        min_distance: np.ndarray,
    ) -> None:
        """Write the rows of the step just taken (``steps`` [B]: each episode's step count
        after it) of every running episode."""
        for b, episode in enumerate(self._running):
            if episode is not None:
                record_step(
                    b,
                    int(steps[b]),
                    robot_position,
                    robot_velocity,
                    human_position,
                    reward,
                    min_distance,
                    *episode.buffers,
                )

    def finish(
        self, index: int, steps: int, outcome: str, collided_with: tuple[str, ...] = ()
    ) -> EpisodeRecord:
        """Slot ``index``'s episode ended after step ``steps`` with ``outcome``
        (``collided_with``: what a collision hit, "human" and/or "obstacle")."""
        episode = self._running[index]
        if episode is None:
            raise RuntimeError(f"episode {index} is not being recorded (reset it first)")
        k, layout = steps, episode.layout
        robot_position, robot_velocity, human_position, rewards, min_step = episode.buffers
        record = EpisodeRecord(
            dt=self.dt,
            robot_position=robot_position[: k + 1],
            robot_velocity=robot_velocity[: k + 1],
            human_position=human_position[: k + 1],
            human_radius=layout.radius.copy(),
            robot_radius=episode.robot_radius,
            robot_start=np.array(layout.robot_start, dtype=float),
            robot_goal=np.array(layout.robot_goal, dtype=float),
            rewards=rewards[:k],
            min_step_distance=min_step[:k],
            outcome=outcome,
            human_goal=episode.human_goal,
            collided_with=collided_with,
        )
        self.finished[index] = record
        self._running[index] = None
        if self.fused:
            self.buffers = None
        return record
