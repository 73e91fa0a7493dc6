"""socialzoo: social robot navigation among simulated crowds (ORCA, SFM, HSFM).

    import socialzoo
    env = socialzoo.parallel_env(scenario="cc", human_model="hsfm", n_humans=5)
    observations, infos = env.reset(seed=1000)

``socialzoo.env(...)`` is the same environment through PettingZoo's AEC API, and
``gymnasium.make("socialzoo/SocialNav-v0", ...)`` the robot-only Gymnasium view. With
PettingZoo >= 1.28 (which keeps an env registry) ``pettingzoo.make("parallel",
"socialzoo/SocialNav-v0", ...)`` and ``pettingzoo.make("aec", ...)`` build them too.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import pettingzoo

from socialzoo.utils.version import __version__

#: The default config's time limit in robot steps (50 s / 0.25 s; tested against EnvConfig).
_DEFAULT_MAX_STEPS = 200
#: The env's id in Gymnasium's registry and (PettingZoo >= 1.28) PettingZoo's.
ENV_ID = "socialzoo/SocialNav-v0"
gymnasium.register(id=ENV_ID, entry_point="socialzoo.envs.gym:SocialNavGymEnv",
                   max_episode_steps=_DEFAULT_MAX_STEPS)
if hasattr(pettingzoo, "register"):  # PettingZoo's env registry (1.28 on)
    pettingzoo.register("parallel", ENV_ID, entry_point="socialzoo:parallel_env")
    pettingzoo.register("aec", ENV_ID, entry_point="socialzoo:env")

from socialzoo.experiments.resolvers import register_resolvers as _register_resolvers  # noqa: E402

_register_resolvers()  # the configs' ${sz.scaled:...}, ${sz.jobs:...}

from socialzoo.envs.crowd_control import register_crowd_controller as _register_crowd  # noqa: E402


def _learned_crowd(config: Any):
    """EnvConfig(human_policy="learned")'s controller: the crowd of its human_checkpoint
    (built here, above the layers, so that the envs never import the policies)."""
    from socialzoo.policies.learned_human import LearnedCrowd

    return LearnedCrowd.from_config(config)


_register_crowd("learned", _learned_crowd)


def parallel_env(**options: Any):
    """The PettingZoo ParallelEnv; options are the fields of :class:`socialzoo.envs.EnvConfig`."""
    from socialzoo.envs.parallel import SocialNavParallelEnv

    return SocialNavParallelEnv(**options)


def env(**options: Any):
    """The same environment through PettingZoo's AEC API (``parallel_to_aec``)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(**options))


__all__ = ["ENV_ID", "__version__", "env", "parallel_env"]
