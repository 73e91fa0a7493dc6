"""Policies: robot policies behind one interface, and the scripted human policy."""

from socialzoo.policies.scripted import ScriptedHuman, ScriptedHumanModule

__all__ = ["ScriptedHuman", "ScriptedHumanModule"]
