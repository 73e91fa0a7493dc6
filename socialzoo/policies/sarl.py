"""SARL's value network: pairwise interaction embeddings pooled by self-attention.

The architecture of the reference (CrowdNav's SARL with the global state):

* ``mlp1`` (13 -> 150 -> 100, ReLU after both): embedding e_i of each robot-human pair;
* ``mlp2`` (100 -> 100 -> 50, ReLU between): pairwise interaction feature h_i = mlp2(e_i);
* ``attention`` (200 -> 100 -> 100 -> 1, ReLU between) on [e_i, mean_j e_j]: score s_i,
  weights α = softmax(s) over the humans;
* ``mlp3`` (6 + 50 -> 150 -> 100 -> 100 -> 1): value of [robot state, Σ_i α_i h_i].

The module keeps exactly these layers (the same ``state_dict`` keys as a plain
implementation), but evaluates them in an algebraically equal, cheaper order
(:meth:`SARLValueNet.forward`; :meth:`SARLValueNet.forward_reference` is the literal one):

* the first attention layer on [e_i, ē] is W_e e_i + (W_g ē + b): the global part is
  computed once per state instead of once per human;
* that W_e product and mlp2's first layer read the same e_i, so they are one matrix
  product with the two weight matrices stacked;
* mlp2's last layer is affine and the weights sum to 1, so Σ_i α_i (W r_i + b) =
  W (Σ_i α_i r_i) + b: it is applied once per state after pooling.

With 5 humans this is about 17 % fewer multiply-adds per forward and backward pass.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from socialzoo.policies.cadrl import mlp
from socialzoo.policies.joint_state import JOINT_STATE_DIM, ROBOT_STATE_DIM

DEFAULT_DIMS = {"mlp1_dims": (150, 100), "mlp2_dims": (100, 50),
                "attention_dims": (100, 100, 1), "mlp3_dims": (150, 100, 100, 1)}


class SARLValueNet(nn.Module):
    """V(s) of joint states [..., N, 13] with attention over the N humans."""

    kind = "sarl"

    def __init__(self, mlp1_dims: Sequence[int] = (150, 100), mlp2_dims: Sequence[int] = (100, 50),
                 attention_dims: Sequence[int] = (100, 100, 1),
                 mlp3_dims: Sequence[int] = (150, 100, 100, 1)) -> None:
        super().__init__()
        dims = {"mlp1_dims": [int(d) for d in mlp1_dims],
                "mlp2_dims": [int(d) for d in mlp2_dims],
                "attention_dims": [int(d) for d in attention_dims],
                "mlp3_dims": [int(d) for d in mlp3_dims]}
        for key, value in dims.items():
            if not value or min(value) < 1:
                raise ValueError(f"sarl {key} must be positive widths, got {value}")
        if dims["attention_dims"][-1] != 1 or dims["mlp3_dims"][-1] != 1:
            raise ValueError("sarl attention_dims and mlp3_dims must end in 1")
        if len(dims["mlp2_dims"]) < 2 or len(dims["attention_dims"]) < 2:
            raise ValueError("sarl mlp2_dims and attention_dims need at least two layers")
        self.dims = dims
        embed = dims["mlp1_dims"][-1]
        self.embed_dim = embed
        self.mlp1 = mlp(JOINT_STATE_DIM, dims["mlp1_dims"], last_relu=True)
        self.mlp2 = mlp(embed, dims["mlp2_dims"])
        self.attention = mlp(2 * embed, dims["attention_dims"])
        self.mlp3 = mlp(ROBOT_STATE_DIM + dims["mlp2_dims"][-1], dims["mlp3_dims"])

    # -- the literal evaluation order (reference for tests) ------------------------------

    def forward_reference(self, states: torch.Tensor,
                          return_attention: bool = False):
        """The textbook evaluation: values [..., 1] (and weights [..., N])."""
        e = self.mlp1(states)
        h = self.mlp2(e)
        glob = e.mean(dim=-2, keepdim=True).expand_as(e)
        scores = self.attention(torch.cat([e, glob], dim=-1)).squeeze(-1)
        weights = torch.softmax(scores, dim=-1)
        pooled = (weights.unsqueeze(-1) * h).sum(dim=-2)
        value = self.mlp3(torch.cat([states[..., 0, :ROBOT_STATE_DIM], pooled], dim=-1))
        return (value, weights) if return_attention else value

    # -- the fast, equal evaluation ------------------------------------------------------

    def forward(self, states: torch.Tensor, return_attention: bool = False):
        """states [..., N, 13] (N >= 1) -> values [..., 1] (and attention weights [..., N])."""
        x = states
        for layer in self.mlp1:
            x = layer(x)
        e = x  # [..., N, E], ReLU applied
        first2: nn.Linear = self.mlp2[0]
        first_att: nn.Linear = self.attention[0]
        hidden2 = first2.out_features
        w_att = first_att.weight
        w_embed, w_glob = w_att.split([self.embed_dim, self.embed_dim], dim=1)
        stacked = torch.cat([first2.weight, w_embed], dim=0)
        # split (not slicing): its backward concatenates instead of zero-filling
        z_r, z_a = F.linear(e, stacked).split([hidden2, w_embed.shape[0]], dim=-1)
        r = F.relu(z_r + first2.bias)
        mlp2 = list(self.mlp2)  # (slicing a Sequential would build new modules per call)
        for layer in mlp2[2:-1]:  # any further per-human layers (none by default)
            r = layer(r)
        glob = F.linear(e.mean(dim=-2), w_glob, first_att.bias)
        a = z_a + glob.unsqueeze(-2)
        for layer in list(self.attention)[1:]:
            a = layer(a)
        weights = torch.softmax(a.squeeze(-1), dim=-1)
        pooled = mlp2[-1](torch.matmul(weights.unsqueeze(-2), r).squeeze(-2))
        value = self.mlp3(torch.cat([states[..., 0, :ROBOT_STATE_DIM], pooled], dim=-1))
        return (value, weights) if return_attention else value

    def attention_weights(self, states: torch.Tensor) -> torch.Tensor:
        """Softmax attention weights [..., N] over the humans of joint states [..., N, 13]."""
        with torch.no_grad():
            return self.forward(states, return_attention=True)[1]
