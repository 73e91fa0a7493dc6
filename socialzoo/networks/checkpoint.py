"""The checkpoint format of socialzoo's trained robot policies (format version 1).

A checkpoint is one ``torch.save`` file holding only tensors and plain Python values
(it loads with ``torch.load(weights_only=True)``)::

    {
      "format": "socialzoo.value_policy",
      "format_version": 1,
      "policy": "cadrl" | "sarl" | "lstm_rl_value" | "lstm_rl",
      "network": {"kind": "sarl", "dims": {...}},        # rebuilds the architecture
      "observation_layout": {...},                       # socialzoo.networks.joint_state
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

Loading verifies the file before trusting it: the archive's CRC-32 checksums (a damaged
byte anywhere fails), the format name and version, the observation layout, weights present
and finite, and their names and shapes against the recorded network (or the network kind's
defaults where a checkpoint records no dims); it fails with a message naming the problem.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path
from typing import Any

import torch

from socialzoo.networks.joint_state import OBSERVATION_LAYOUT, check_layout
from socialzoo.networks.registry import build_network
from socialzoo.utils.io import atomic_write_bytes

FORMAT = "socialzoo.value_policy"
FORMAT_VERSION = 1


def save_checkpoint(path: str | os.PathLike, payload: dict[str, Any]) -> None:
    """Write ``payload`` (completed with the format fields) atomically."""
    full = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "observation_layout": OBSERVATION_LAYOUT,
        **payload,
    }
    buffer = io.BytesIO()
    torch.save(full, buffer)
    atomic_write_bytes(path, buffer.getvalue())


def load_checkpoint(path: str | os.PathLike, verify_weights: bool = True) -> dict[str, Any]:
    """Read and validate a checkpoint; ValueError/FileNotFoundError with a clear message.

    ``verify_weights=False`` leaves :func:`check_weights` to a caller that first checks
    what kind of policy the file holds."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(
            f"checkpoint {str(path)!r} is a directory, not a checkpoint file "
            f"(e.g. {str(path / 'checkpoints' / 'best.pt')!r})"
        )
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {str(path)!r} does not exist")
    _check_archive(path)
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # not a torch file, or unsafe content
        raise ValueError(f"{str(path)!r} is not a socialzoo checkpoint: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ValueError(
            f"{str(path)!r} is not a socialzoo value-policy checkpoint "
            f"(format {data.get('format') if isinstance(data, dict) else None!r}, "
            f"expected {FORMAT!r})"
        )
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise ValueError(
            f"checkpoint {str(path)!r} has format version {version!r}; this "
            f"socialzoo reads version {FORMAT_VERSION}"
        )
    check_layout(data.get("observation_layout"), f"checkpoint {str(path)!r}")
    if verify_weights:
        check_weights(data, f"checkpoint {str(path)!r}")
    return data


def _check_archive(path: Path) -> None:
    """ValueError when a torch zip archive fails its CRC-32 checks (damaged bytes)."""
    if not zipfile.is_zipfile(path):
        return  # not an archive: torch.load names what it is
    try:
        with zipfile.ZipFile(path) as archive:
            bad = archive.testzip()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise ValueError(f"checkpoint {str(path)!r} is damaged: {exc}") from None
    if bad is not None:
        raise ValueError(
            f"checkpoint {str(path)!r} is damaged: record {bad!r} fails its CRC-32 check"
        )


def check_weights(data: dict[str, Any], label: str = "checkpoint") -> None:
    """ValueError when a loaded checkpoint's ``weights`` are missing, not finite, or do not
    fit its network (names and shapes; a network kind socialzoo cannot build, such as the
    learned crowd's, is checked by its own loader)."""
    weights = data.get("weights")
    if not isinstance(weights, dict) or not weights:
        raise ValueError(f"{label} holds no weights")
    for name, tensor in weights.items():
        if not isinstance(tensor, torch.Tensor):
            raise ValueError(f"{label}: weight {name!r} is not a tensor ({type(tensor).__name__})")
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            bad = int((~torch.isfinite(tensor)).sum())
            raise ValueError(
                f"{label}: weight {name!r} holds {bad} non-finite value(s) "
                f"(NaN / inf): the run that wrote it diverged"
            )
    spec = data.get("network")
    try:
        net = build_network(spec) if isinstance(spec, dict) else None
    except (ValueError, TypeError):
        net = None  # a kind this socialzoo cannot build: its loader checks it
    if net is None:
        return
    expected = {k: tuple(v.shape) for k, v in net.state_dict().items()}
    found = {k: tuple(v.shape) for k, v in weights.items()}
    missing = sorted(set(expected) - set(found))
    extra = sorted(set(found) - set(expected))
    wrong = [
        f"{k}: {found[k]}, the network has {expected[k]}"
        for k in sorted(expected)
        if k in found and found[k] != expected[k]
    ]
    if missing or extra or wrong:
        raise ValueError(
            f"{label}: its weights do not fit its network {spec}: "
            + "; ".join(
                [
                    *([f"missing {missing}"] if missing else []),
                    *([f"unexpected {extra}"] if extra else []),
                    *wrong,
                ]
            )
        )


def network_from_checkpoint(data: dict[str, Any]) -> torch.nn.Module:
    """The network of a loaded checkpoint, its weights in place, in eval mode."""
    net = build_network(data["network"])
    net.load_state_dict(data["weights"])
    net.eval()
    return net


def load_policy_network(
    checkpoint: str | os.PathLike | None, kind: str, policy: str
) -> tuple[torch.nn.Module, dict[str, Any]]:
    """(network, the checkpoint's fields but its weights and training state) of the
    ``train.py`` checkpoint a policy acts with; ValueError naming ``policy`` when no
    checkpoint is given or it holds another ``kind`` of network."""
    if checkpoint is None:
        raise ValueError(
            f"policy {policy!r} needs checkpoint=PATH (a train.py checkpoint "
            "such as runs/<run>/checkpoints/best.pt)"
        )
    data = load_checkpoint(checkpoint)
    if data["network"]["kind"] != kind:
        raise ValueError(
            f"checkpoint {str(checkpoint)!r} holds a "
            f"{data['network']['kind']!r} network, not {kind!r}"
        )
    return network_from_checkpoint(data), {
        k: v for k, v in data.items() if k not in ("weights", "training")
    }
