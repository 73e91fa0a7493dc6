"""The checkpoint format of socialzoo's trained robot policies (format version 1).

A checkpoint is one ``torch.save`` file holding only tensors and plain Python values
(it loads with ``torch.load(weights_only=True)``)::

    {
      "format": "socialzoo.value_policy",
      "format_version": 1,
      "policy": "cadrl" | "sarl" | "lstm_rl_value" | "lstm_rl",
      "network": {"kind": "sarl", "dims": {...}},        # rebuilds the architecture
      "observation_layout": {...},                       # socialzoo.policies.joint_state
      "weights": {name: tensor},                         # the network's state_dict
      "env": {...},                                      # EnvConfig of the training env
      "config": {...},                                   # the resolved train.py config
      "episode": int,                                    # RL episodes done
      "validation": {...} | None,                        # its latest validation summary
      "training": {...} | None,                          # resume state (last.pt only)
    }

``training`` (for ``resume=true``) holds the optimizer (momentum buffer, lr) and the
schedule position, the target network, the replay memory (entries, ring cursor, sampling
generator), the weights the next in-flight episode is collected with, the best
validation return so far, the pending validations and the torch RNG state; for the
actor-critic ``lstm_rl`` (:mod:`socialzoo.rl.ac_trainer`) it holds the learner's state
(weights, Adam, minibatch generator, PPO settings), the best validation return, the next
validation episode and the torch RNG state. (The format name, "socialzoo.value_policy",
predates the actor-critic and is kept so that older files still load.)

Loading checks the format name and version and the observation layout, and fails with a
message naming the difference.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import torch

from socialzoo.io import atomic_write_bytes
from socialzoo.policies.joint_state import OBSERVATION_LAYOUT, check_layout

FORMAT = "socialzoo.value_policy"
FORMAT_VERSION = 1


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    """Write ``payload`` (completed with the format fields) atomically."""
    full = {"format": FORMAT, "format_version": FORMAT_VERSION,
            "observation_layout": OBSERVATION_LAYOUT, **payload}
    buffer = io.BytesIO()
    torch.save(full, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """Read and validate a checkpoint; ValueError/FileNotFoundError with a clear message."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {str(path)!r} does not exist")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # not a torch file, or unsafe content
        raise ValueError(f"{str(path)!r} is not a socialzoo checkpoint: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(f"{str(path)!r} is not a socialzoo value-policy checkpoint "
                         f"(format {data.get('format') if isinstance(data, dict) else None!r}, "
                         f"expected {FORMAT!r})")
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(f"checkpoint {str(path)!r} has format version {version!r}; this "
                         f"socialzoo reads version {FORMAT_VERSION}")
    check_layout(data.get("observation_layout"), f"checkpoint {str(path)!r}")
    return data


def build_network(spec: dict[str, Any]) -> torch.nn.Module:
    """The network of a checkpoint's ``network`` entry (untrained): a value network
    (``cadrl``, ``sarl``, ``lstm_rl_value``) or the actor-critic ``lstm_rl``."""
    from socialzoo.policies.learned import VALUE_NETWORKS
    from socialzoo.policies.lstm_rl import LSTMRLActorCritic

    networks = {**VALUE_NETWORKS, LSTMRLActorCritic.kind: LSTMRLActorCritic}
    kind = spec.get("kind")
    if kind not in networks:
        raise ValueError(f"unknown network {kind!r}; known: {sorted(networks)}")
    return networks[kind](**spec.get("dims", {}))


def network_from_checkpoint(data: dict[str, Any]) -> torch.nn.Module:
    net = build_network(data["network"])
    net.load_state_dict(data["weights"])
    net.eval()
    return net
