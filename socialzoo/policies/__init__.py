"""Policies: robot policies behind one interface, and the scripted human policy."""

from socialzoo.policies import baselines as _baselines  # noqa: F401  (registers bp, ssp)
from socialzoo.policies import learned as _learned  # noqa: F401  (cadrl, sarl, lstm_rl_value)
from socialzoo.policies import learned_ac as _learned_ac  # noqa: F401  (registers lstm_rl)
from socialzoo.policies.base import POLICIES, RobotPolicy, make_policy, register_policy
from socialzoo.policies.scripted import ScriptedHuman, ScriptedHumanModule

__all__ = ["POLICIES", "RobotPolicy", "ScriptedHuman", "ScriptedHumanModule", "make_policy",
           "register_policy"]
