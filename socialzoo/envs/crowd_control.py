"""External crowd controllers: what drives the env's learned humans.

A crowd controller is any object with :meth:`CrowdController.intent`: from the env's human
observation parts (float32: ``own`` [B, N, 10], ``seen_robot`` [B, N, 6], ``others``
[B, N, N-1, 7]; :mod:`socialzoo.envs.observations`) it gives every human's preferred
velocity [B, N, 2] (m/s, world frame, float64); the env applies it to the humans of
``EnvConfig.learned_humans`` that get no action from outside, and the motion model's
dynamics act underneath (the norm is clipped to the human's v0).

The env core receives such an object (``SocialNavCore(config, crowd=...)``) or, for
``EnvConfig(human_policy=NAME)``, builds one with the factory registered under NAME
(:func:`register_crowd_controller`). ``"learned"`` (a trained crowd checkpoint,
``human_checkpoint=PATH``) is registered by the ``socialzoo`` package itself, so the envs
never load a checkpoint nor import the policies.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from socialzoo.utils.registry import Registry

if TYPE_CHECKING:  # annotations only: importing this module loads no simulator
    import numpy as np

    from socialzoo.envs.config import EnvConfig


@runtime_checkable
class CrowdController(Protocol):
    """Preferred velocities of every human from the humans' observation parts."""

    def intent(self, own: np.ndarray, seen_robot: np.ndarray, others: np.ndarray) -> np.ndarray:
        """[B, N, 2] preferred velocities (m/s, world frame)."""
        ...


#: human_policy name -> factory building the controller of an EnvConfig.
CROWD_CONTROLLERS = Registry("crowd controller", sets_name=False)


def register_crowd_controller(
    name: str, factory: Callable[[EnvConfig], CrowdController] | None = None
) -> Any:
    """Register the factory of ``EnvConfig(human_policy=name)``'s crowd controller: the
    decorator ``@register_crowd_controller("x")`` or ``register_crowd_controller("x", f)``."""
    if name == "scripted":
        raise ValueError("'scripted' is the motion model itself, not a crowd controller")
    return CROWD_CONTROLLERS.register(name, factory)


def make_crowd_controller(config: EnvConfig) -> CrowdController:
    """The crowd controller of ``config.human_policy`` (built by its registered factory)."""
    factory = CROWD_CONTROLLERS.get(config.human_policy)
    if factory is None:
        raise ValueError(
            f"no crowd controller is registered for human_policy="
            f"{config.human_policy!r}; registered: {sorted(CROWD_CONTROLLERS)}"
        )
    return check_crowd_controller(factory(config))


def check_crowd_controller(crowd: object) -> CrowdController:
    """``crowd`` itself; TypeError when it has no ``intent`` method."""
    if not isinstance(crowd, CrowdController):
        raise TypeError(
            f"a crowd controller needs an intent(own, seen_robot, others) "
            f"method; got {type(crowd).__name__}"
        )
    return crowd
