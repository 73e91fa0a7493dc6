"""Crowd simulation core: agent-state arrays, motion models and ``rollout``.

Models (registered by name): "sfm" (Social Force Model), "hsfm" (Headed SFM with the
study's total-force heading), "hsfm_original" (desired-force heading), "orca"; a crowd may
mix them, one per agent (:class:`MixedModel`, :func:`make_crowd_model`). All computations
are float64 and batched over B independent crowds.
"""

from socialzoo.sim import force_models as _force_models  # noqa: F401  (registers models)
from socialzoo.sim import orca as _orca  # noqa: F401  (registers "orca")
from socialzoo.sim.mixed import MixedModel, make_crowd_model
from socialzoo.sim.models import (
    MODELS,
    MotionModel,
    advance_episodes,
    make_model,
    register_model,
)
from socialzoo.sim.obstacles import PackedObstacles, circle_to_polygon, pack_obstacles
from socialzoo.sim.rollout import rollout
from socialzoo.sim.state import CrowdState, Drive, Recorder, RobotState, wrap_angle
from socialzoo.sim.substep import set_sim_threads

__all__ = [
    "MODELS",
    "CrowdState",
    "Drive",
    "MixedModel",
    "MotionModel",
    "PackedObstacles",
    "Recorder",
    "RobotState",
    "advance_episodes",
    "circle_to_polygon",
    "make_crowd_model",
    "make_model",
    "pack_obstacles",
    "register_model",
    "rollout",
    "set_sim_threads",
    "wrap_angle",
]
