"""The network kinds a checkpoint can name: ``network = {"kind": ..., "dims": {...}}``.

Each kind is registered once, by the module that defines it, with
:func:`register_network`; :func:`build_network` rebuilds the (untrained) network of a
checkpoint's ``network`` entry. The kinds: ``cadrl``, ``sarl``, ``lstm_rl_value`` (value
networks), ``lstm_rl`` (the actor-critic) and ``learned_human`` (the learned crowd's actor).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from torch import nn

from socialzoo.utils.registry import Registry

#: kind -> builder (a network class or a function) taking the checkpoint's ``dims``.
NETWORKS = Registry("network kind", sets_name=False)


def register_network(kind: str, builder: Callable[..., nn.Module] | None = None) -> Any:
    """Register a network class (or a builder function) under ``kind``: the decorator
    ``@register_network("x")`` or ``register_network("x", builder)``."""
    return NETWORKS.register(kind, builder)


def build_network(spec: Mapping[str, Any]) -> nn.Module:
    """The untrained network of a checkpoint's ``network`` entry (``kind``, ``dims``)."""
    kind = spec.get("kind")
    if not isinstance(kind, str) or kind not in NETWORKS:
        raise ValueError(f"unknown network {kind!r}; known: {sorted(NETWORKS)}")
    return NETWORKS[kind](**spec.get("dims", {}))
