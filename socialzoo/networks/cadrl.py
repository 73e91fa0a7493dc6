"""CADRL's value network: an MLP on one robot-human joint state; many humans -> minimum.

``CADRLValueNet`` maps joint states [..., N, 13] (see :mod:`.joint_state`) to values
[..., 1]: the MLP (13 -> 150 -> 100 -> 100 -> 1, ReLU between layers, as the reference's
``mlp_dims = 150, 100, 100, 1``) scores every pair and the value of the whole crowd is the
minimum over the humans. It is trained with one human (the reference) and can be tested
with any number.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

from socialzoo.networks import products
from socialzoo.networks.joint_state import JOINT_STATE_DIM
from socialzoo.networks.registry import register_network


def mlp(input_dim: int, dims: Sequence[int], last_relu: bool = False) -> nn.Sequential:
    """Linear layers of the given widths with ReLU between them (CrowdNav's ``mlp``)."""
    layers: list[nn.Module] = []
    sizes = [input_dim, *dims]
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i != len(sizes) - 2 or last_relu:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


@register_network("cadrl")
class CADRLValueNet(nn.Module):
    """V(s) = min over humans of MLP(joint state of the robot with that human)."""

    kind = "cadrl"

    def __init__(self, mlp_dims: Sequence[int] = (150, 100, 100, 1)) -> None:
        super().__init__()
        dims = [int(d) for d in mlp_dims]
        if not dims or dims[-1] != 1 or min(dims) < 1:
            raise ValueError(f"cadrl mlp_dims must be positive widths ending in 1, got {dims}")
        self.dims = {"mlp_dims": dims}
        self.value_network = mlp(JOINT_STATE_DIM, dims)

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """states [..., N, 13] (N >= 1) -> values [..., 1].

        Without autograd (action selection, target values) the layers run through
        :mod:`socialzoo.networks.products` on flat [rows, 13] matrices (the same values).
        """
        if torch.is_grad_enabled() or states.dim() < 2:
            return self.value_network(states).amin(dim=-2)
        linears = self.__dict__.get("_linears")
        if linears is None:
            linears = self.__dict__["_linears"] = [
                m for m in self.value_network if isinstance(m, nn.Linear)
            ]
        a = states.reshape(-1, states.shape[-1])
        for i, layer in enumerate(linears):
            a = products.linear(a, layer.weight, layer.bias, relu=i < len(linears) - 1)
        return a.view(*states.shape[:-1], 1).amin(dim=-2)
