"""The ``device`` option of training, evaluation and the torchrl envs.

``device`` says where the networks, their optimizers, replay memories and losses live, and
where a torchrl env hands out its tensors: ``"cpu"`` (the default), ``"cuda"`` or
``"cuda:N"``. The simulator always runs on the CPU (numba), and so do the crowds' own
policies; a device never changes a run's identity (:mod:`socialzoo.utils.run_dirs` leaves it
out), only its speed and float round-off.

:func:`resolve_device` checks the option before any work: a malformed string, a device
kind other than cpu / cuda, or CUDA asked for where ``torch.cuda.is_available()`` is False
(or an index past the GPUs there are) is a ValueError naming the value.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import torch
from torch import nn

__all__ = ["DEVICES", "OnDevice", "cpu_copy", "on_device", "resolve_device"]

#: The accepted spellings: ``cpu``, ``cuda`` and ``cuda:N``.
DEVICES = ("cpu", "cuda", "cuda:N")
_PATTERN = re.compile(r"(cpu|cuda(:\d+)?)")


def resolve_device(value: Any, name: str = "device") -> torch.device:
    """``value`` (a string such as ``"cuda:0"``, or a ``torch.device``) as a torch device.

    Raises:
        ValueError: naming ``name`` and the value: not one of cpu / cuda / cuda:N, or CUDA
            asked for and not available (or no such GPU index).
    """
    if isinstance(value, torch.device):
        text = str(value)
    elif isinstance(value, str):
        text = value.strip()
    else:
        raise ValueError(f"{name} must be one of {list(DEVICES)} (a string), got {value!r}")
    if not _PATTERN.fullmatch(text):
        raise ValueError(f"{name} must be one of {list(DEVICES)}, got {value!r}")
    device = torch.device(text)
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ValueError(f"{name}={value!r} asks for CUDA, but torch.cuda.is_available() "
                             f"is False on this machine (torch {torch.__version__}); use "
                             f"{name}=cpu")
        count = torch.cuda.device_count()
        if device.index is not None and device.index >= count:
            raise ValueError(f"{name}={value!r}: this machine has {count} CUDA device(s) "
                             f"(cuda:0 .. cuda:{count - 1})")
    return device


def cpu_copy(value: Any) -> Any:
    """``value`` with every tensor in it (nested in dicts, lists, tuples) as a CPU tensor
    that shares no memory with a live one: what checkpoints hold, so that they load on any
    machine."""
    if isinstance(value, torch.Tensor):
        return value.detach().clone() if value.device.type == "cpu" else value.detach().cpu()
    if isinstance(value, dict):
        return {k: cpu_copy(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(cpu_copy(v) for v in value)
    return value


def _move(value: Any, device: torch.device) -> Any:
    """Tensors in ``value`` (nested in tuples, lists and dicts) moved to ``device``."""
    if isinstance(value, torch.Tensor):
        return value.to(device)
    if isinstance(value, tuple):
        return type(value)(*(_move(v, device) for v in value)) if hasattr(value, "_fields") \
            else tuple(_move(v, device) for v in value)
    if isinstance(value, list):
        return [_move(v, device) for v in value]
    if isinstance(value, dict):
        return {k: _move(v, device) for k, v in value.items()}
    return value


class OnDevice(nn.Module):
    """A network run on ``device`` for callers that hand it CPU tensors and read the
    results on the CPU (the robot policies of :mod:`socialzoo.policies`).

    Calling it, or any of the network's own methods (``attention_weights``,
    ``probabilities``, ``trace``, ...) through it, moves tensor arguments to ``device`` and
    tensor results back to the CPU. ``module`` is the network itself (on ``device``).
    """

    def __init__(self, module: nn.Module, device: torch.device) -> None:
        super().__init__()
        self.module = module.to(device)
        self.device = device

    def forward(self, *args: Any, **kwargs: Any) -> Any:
        out = self.module(*_move(args, self.device), **_move(kwargs, self.device))
        return _move(out, torch.device("cpu"))

    def __getattr__(self, name: str) -> Any:
        try:
            return super().__getattr__(name)  # parameters, buffers, submodules, "module"
        except AttributeError:
            pass
        attribute = getattr(self.module, name)
        if not callable(attribute) or isinstance(attribute, nn.Module):
            return attribute
        return self._wrap(attribute)

    def _wrap(self, method: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any, **kwargs: Any) -> Any:
            out = method(*_move(args, self.device), **_move(kwargs, self.device))
            return _move(out, torch.device("cpu"))

        return call


def on_device(module: nn.Module, device: Any) -> nn.Module:
    """``module`` itself on the CPU, else wrapped in :class:`OnDevice` (see there)."""
    device = resolve_device(device)
    if device.type == "cpu":
        return module
    return OnDevice(module, device)
