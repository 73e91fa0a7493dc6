"""The network kinds a checkpoint can name: ``network = {"kind": ..., "dims": {...}}``.

Each kind is registered once, by the module that defines it, with
:func:`register_network`; :func:`build_network` rebuilds the (untrained) network of a
checkpoint's ``network`` entry. The kinds: ``cadrl``, ``sarl``, ``lstm_rl_value`` (value
networks), ``lstm_rl`` (the actor-critic) and ``learned_human`` (the learned crowd's actor).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from torch import nn

Builder = TypeVar("Builder", bound=Callable[..., nn.Module])

#: kind -> builder (a network class or a function) taking the checkpoint's ``dims``.
NETWORKS: dict[str, Callable[..., nn.Module]] = {}


def register_network(kind: str) -> Callable[[Builder], Builder]:
    """Decorator registering a network class (or a builder function) under ``kind``."""

    def decorate(builder: Builder) -> Builder:
        if kind in NETWORKS:
            raise ValueError(f"network kind {kind!r} is already registered")
        NETWORKS[kind] = builder
        return builder

    return decorate


def build_network(spec: Mapping[str, Any]) -> nn.Module:
    """The untrained network of a checkpoint's ``network`` entry (``kind``, ``dims``)."""
    kind = spec.get("kind")
    if kind not in NETWORKS:
        raise ValueError(f"unknown network {kind!r}; known: {sorted(NETWORKS)}")
    return NETWORKS[kind](**spec.get("dims", {}))
