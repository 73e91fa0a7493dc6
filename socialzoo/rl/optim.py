"""SGD with momentum over one flat parameter buffer (the update's lean optimizer step).

Every parameter of the module becomes a view into one contiguous tensor, and its gradient
a view into another, so zeroing the gradients is one ``zero_`` and the step is two
in-place operations on ~10^5 floats instead of a few per parameter tensor. The rule is
exactly ``torch.optim.SGD(lr, momentum, dampening=0, nesterov=False)``: the momentum
buffer starts as the first gradient, then b = μ b + g, and p -= lr b.
"""

from __future__ import annotations

import torch
from torch import nn


class FlatSGD:
    """Momentum SGD of all parameters of ``module`` (which it re-points to flat storage)."""

    def __init__(self, module: nn.Module, lr: float, momentum: float = 0.9) -> None:
        if not lr > 0:
            raise ValueError(f"learning rate must be > 0, got {lr!r}")
        if not 0 <= momentum < 1:
            raise ValueError(f"momentum must be in [0, 1), got {momentum!r}")
        self.lr = float(lr)
        self.momentum = float(momentum)
        params = [p for p in module.parameters() if p.requires_grad]
        total = sum(p.numel() for p in params)
        dtype, device = params[0].dtype, params[0].device
        self.flat = torch.zeros(total, dtype=dtype, device=device)
        self.grad = torch.zeros(total, dtype=dtype, device=device)
        self.buffer = torch.zeros(total, dtype=dtype, device=device)
        self.started = False
        offset = 0
        with torch.no_grad():
            for p in params:
                k = p.numel()
                self.flat[offset:offset + k].copy_(p.reshape(-1))
                p.data = self.flat[offset:offset + k].view_as(p)
                p.grad = self.grad[offset:offset + k].view_as(p)
                offset += k
        self.params = params

    def zero_grad(self) -> None:
        self.grad.zero_()

    @torch.no_grad()
    def step(self) -> None:
        if self.momentum:
            if self.started:
                self.buffer.mul_(self.momentum).add_(self.grad)
            else:
                self.buffer.copy_(self.grad)
                self.started = True
            self.flat.add_(self.buffer, alpha=-self.lr)
        else:
            self.flat.add_(self.grad, alpha=-self.lr)

    def state_dict(self) -> dict:
        return {"lr": self.lr, "momentum": self.momentum, "started": self.started,
                "buffer": self.buffer.clone() if self.buffer.device.type == "cpu"
                else self.buffer.cpu()}

    def load_state_dict(self, state: dict) -> None:
        if state["buffer"].shape != self.buffer.shape:
            raise ValueError("optimizer state is for a network of another size")
        self.lr = float(state["lr"])
        self.momentum = float(state["momentum"])
        self.started = bool(state["started"])
        self.buffer.copy_(state["buffer"])
