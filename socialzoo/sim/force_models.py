"""SFM and HSFM behind the :class:`~socialzoo.sim.models.MotionModel` interface."""

from __future__ import annotations

from functools import partial

import numpy as np

from socialzoo.sim.hsfm import HSFM_CHOICES, HSFM_DEFAULTS, hsfm_advance, hsfm_advance_parallel
from socialzoo.sim.models import SteppedModel, register_model
from socialzoo.sim.obstacles import PackedObstacles
from socialzoo.sim.sfm import SFM_CHOICES, SFM_DEFAULTS, sfm_advance, sfm_advance_parallel
from socialzoo.sim.state import CrowdState, Drive, Recorder, RobotState
from socialzoo.sim.substep import thread_chunks

_FORCE_POSITIVE = ("mass", "tau", "B", "D")


_NEUTRAL_IO: dict[tuple[int, int], tuple[Drive, RobotState, Recorder, np.ndarray]] = {}


def kernel_io(
    state: CrowdState, drive: Drive | None, robot: RobotState | None, recorder: Recorder | None
) -> tuple[Drive, RobotState, bool, Recorder, np.ndarray]:
    """Fill the optional arguments of ``advance`` with their neutral defaults.

    Returns (drive, robot, has_robot, recorder, min_robot_dist) where
    ``min_robot_dist`` is a fresh [B] array of +inf for the kernel to lower (a copy of a
    cached one). The neutral objects are cached per (B, N): the kernels never write to
    them (an absent robot is not moved), so sharing them is safe and keeps the per-call
    overhead low.
    """
    key = state.position.shape[:2]  # (B, N)
    neutral = _NEUTRAL_IO.get(key)
    if neutral is None:
        neutral = (
            Drive.scripted(*key),
            RobotState.absent(key[0]),
            Recorder.empty(),
            np.full(key[0], np.inf),
        )
        _NEUTRAL_IO[key] = neutral
    return (
        neutral[0] if drive is None else drive,
        neutral[1] if robot is None else robot,
        robot is not None,
        neutral[2] if recorder is None else recorder,
        neutral[3].copy(),
    )


def _force_args(params: dict) -> tuple[float, ...]:
    return (
        params["mass"],
        params["tau"],
        params["A"],
        params["B"],
        params["C"],
        params["D"],
        params["k1"],
        params["k2"],
        params["obstacle_force"] == "mean",
    )


@register_model("sfm")
class SocialForceModel(SteppedModel):
    """Helbing's Social Force Model with Guo's tangential term (see :mod:`.sfm`)."""

    defaults = SFM_DEFAULTS
    choices = SFM_CHOICES
    positive = _FORCE_POSITIVE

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
        chunks = thread_chunks(state.batch_size)
        kernel = sfm_advance_parallel if chunks > 1 else sfm_advance
        return partial(
            kernel,
            chunks,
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
            obstacles.circles,
            obstacles.edges,
            obstacles.edge_owner,
            obstacles.polyline_closed,
            n_substeps,
            dt,
            *_force_args(self.params),
            min_dist,
            recorder.position,
            recorder.velocity,
            recorder.heading,
            recorder.angular_velocity,
        ), min_dist


class _HeadedSocialForceModel(SteppedModel):
    defaults = HSFM_DEFAULTS
    choices = HSFM_CHOICES
    positive = _FORCE_POSITIVE + ("alpha", "inertia_factor")
    has_heading_state = True
    total_force_heading: bool = True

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
        p = self.params
        chunks = thread_chunks(state.batch_size)
        kernel = hsfm_advance_parallel if chunks > 1 else hsfm_advance
        return partial(
            kernel,
            chunks,
            state.position,
            state.velocity,
            state.heading,
            state.angular_velocity,
            state.body_velocity,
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
            obstacles.circles,
            obstacles.edges,
            obstacles.edge_owner,
            obstacles.polyline_closed,
            n_substeps,
            dt,
            *_force_args(p),
            p["k_o"],
            p["k_d"],
            p["alpha"],
            p["k_lambda"],
            p["inertia_factor"],
            self.total_force_heading,
            min_dist,
            recorder.position,
            recorder.velocity,
            recorder.heading,
            recorder.angular_velocity,
        ), min_dist


@register_model("hsfm")
class HeadedSocialForceModel(_HeadedSocialForceModel):
    """HSFM with the study's modified heading: theta_d = angle of the total force."""

    total_force_heading = True


@register_model("hsfm_original")
class OriginalHeadedSocialForceModel(_HeadedSocialForceModel):
    """HSFM as first published: theta_d = angle of the desired force."""

    total_force_heading = False
