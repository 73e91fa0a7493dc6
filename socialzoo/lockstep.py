"""Moved to :mod:`socialzoo.experiments.lockstep`;
the old import works for one release, with a DeprecationWarning."""

from socialzoo.utils.moved import forward

__getattr__ = forward(__name__, "socialzoo.experiments.lockstep")
