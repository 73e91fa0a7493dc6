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
from dataclasses import dataclass
from typing import cast

import torch
import torch.nn.functional as F
from torch import nn

from socialzoo.networks import products
from socialzoo.networks.cadrl import mlp
from socialzoo.networks.joint_state import JOINT_STATE_DIM, ROBOT_STATE_DIM
from socialzoo.networks.registry import register_network

DEFAULT_DIMS = {
    "mlp1_dims": (150, 100),
    "mlp2_dims": (100, 50),
    "attention_dims": (100, 100, 1),
    "mlp3_dims": (150, 100, 100, 1),
}


@dataclass
class SARLTrace:
    """Intermediates of one evaluation of B states of N humans (rows R = B·N)."""

    inputs: list[torch.Tensor]  # inputs of the mlp1 layers ([R, 13], then [R, width])
    embedding: torch.Tensor  # e [R, E] (after ReLU)
    stacked: torch.Tensor  # [mlp2 first weight; attention W_e] [H2 + A1, E]
    w_glob: torch.Tensor  # attention W_g [A1, E]
    pairwise: torch.Tensor  # r = relu(mlp2 first layer) [B, N, H2]
    embedding_mean: torch.Tensor  # mean_i e_i [B, E]
    att_inputs: list[torch.Tensor]  # inputs of the attention layers after the first
    alpha: torch.Tensor  # attention weights [B, N]
    pooled: torch.Tensor  # sum_i alpha_i r_i [B, H2]
    m_inputs: list[torch.Tensor]  # inputs of the mlp3 layers ([B, 6 + D], ...)
    value: torch.Tensor  # [B, 1]


@register_network("sarl")
class SARLValueNet(nn.Module):
    """V(s) of joint states [..., N, 13] with attention over the N humans."""

    kind = "sarl"

    def __init__(
        self,
        mlp1_dims: Sequence[int] = (150, 100),
        mlp2_dims: Sequence[int] = (100, 50),
        attention_dims: Sequence[int] = (100, 100, 1),
        mlp3_dims: Sequence[int] = (150, 100, 100, 1),
    ) -> None:
        super().__init__()
        dims = {
            "mlp1_dims": [int(d) for d in mlp1_dims],
            "mlp2_dims": [int(d) for d in mlp2_dims],
            "attention_dims": [int(d) for d in attention_dims],
            "mlp3_dims": [int(d) for d in mlp3_dims],
        }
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

    def forward_reference(self, states: torch.Tensor, return_attention: bool = False):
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
        """states [..., N, 13] (N >= 1) -> values [..., 1] (and attention weights [..., N]).

        Without autograd (``no_grad`` / ``inference_mode``: action selection, target
        values) it runs :meth:`infer`, which works in place on flat [rows, features]
        matrices.
        """
        if not torch.is_grad_enabled() and states.dim() >= 2:
            lead, (n, f) = states.shape[:-2], states.shape[-2:]
            value, alpha = self.infer(states.reshape(-1, n, f))
            value = value.view(*lead, 1)
            return (value, alpha.view(*lead, n)) if return_attention else value
        x = states
        for layer in self.mlp1:
            x = layer(x)
        e = x  # [..., N, E], ReLU applied
        # Sequential indexing is typed Module; mlp() builds these first layers as Linear
        first2 = cast(nn.Linear, self.mlp2[0])
        first_att = cast(nn.Linear, self.attention[0])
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

    @torch.no_grad()
    def infer(self, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(values [B, 1], attention weights [B, N]) of states [B, N, 13]: the evaluation
        order of :meth:`trace`, keeping nothing.

        It allocates fewer large temporaries (mlp2's first bias rides in the stacked
        product, the attention's pre-activation is shifted and rectified in place): at 25
        humans x 81 candidates each is over a megabyte, which glibc's allocator can map
        fresh from the kernel on every call (page faults), and the shipped trace was up to
        1.4x slower there (``benchmarks/forward_variants.py``).
        """
        b, n, f = states.shape
        rows = b * n
        mlp1, mlp2 = self._linears("mlp1"), self._linears("mlp2")
        attention, mlp3 = self._linears("attention"), self._linears("mlp3")
        a = states.reshape(rows, f)
        for layer in mlp1:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
        e = a
        first2, att0, last = mlp2[0], attention[0], attention[-1]
        h2, a1 = first2.out_features, att0.out_features
        stacked, stacked_bias = self._stacked()
        z = products.linear(e, stacked, stacked_bias)  # [r pre-activation | W_e e_i]
        r = z[:, :h2].clamp_min_(0)
        for layer in mlp2[1:-1]:  # any further per-human layers (none by default)
            r = products.linear(r, layer.weight, layer.bias, relu=True)
        glob = products.linear(
            e.view(b, n, -1).mean(dim=1), att0.weight[:, self.embed_dim :], att0.bias
        )
        att = z[:, h2:].view(b, n, a1)
        att += glob.unsqueeze(1)
        a = att.clamp_min_(0).view(rows, a1)
        for layer in attention[1:-1]:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
        scores = products.linear(a, last.weight, last.bias).view(b, n)
        alpha = torch.softmax(scores, dim=1)
        pooled = torch.bmm(alpha.unsqueeze(1), r.view(b, n, -1)).squeeze(1)
        a = torch.cat(
            [
                states[:, 0, :ROBOT_STATE_DIM],
                products.linear(pooled, mlp2[-1].weight, mlp2[-1].bias),
            ],
            dim=1,
        )
        for layer in mlp3[:-1]:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
        return products.linear(a, mlp3[-1].weight, mlp3[-1].bias), alpha

    def _stacked(self) -> tuple[torch.Tensor, torch.Tensor]:
        """[mlp2's first weight; attention W_e] and [its bias; 0] (rebuilt per call: the
        optimizer updates the weights in place)."""
        first2, att0 = self._linears("mlp2")[0], self._linears("attention")[0]
        weight = torch.cat([first2.weight, att0.weight[:, : self.embed_dim]], dim=0)
        bias = torch.cat([first2.bias, first2.bias.new_zeros(att0.out_features)])
        return weight, bias

    @torch.no_grad()
    def trace(self, states: torch.Tensor) -> SARLTrace:
        """The fast evaluation of states [B, N, 13] without autograd, keeping every
        intermediate the hand-written gradient (:mod:`socialzoo.rl.fused`) needs."""
        b, n, f = states.shape
        rows = b * n
        x = states.reshape(rows, f)
        mlp1, mlp2 = self._linears("mlp1"), self._linears("mlp2")
        attention, mlp3 = self._linears("attention"), self._linears("mlp3")
        inputs = [x]
        a = x
        for layer in mlp1:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
            inputs.append(a)
        e = inputs.pop()
        first2, hidden = mlp2[0], mlp2[1:-1]
        att0 = attention[0]
        h2, a1 = first2.out_features, att0.out_features
        w_glob = att0.weight[:, self.embed_dim :]
        stacked = self._stacked()[0]
        z = products.linear(e, stacked)
        r = (z[:, :h2] + first2.bias).clamp_min_(0)
        for layer in hidden:  # any further per-human layers (none by default)
            r = products.linear(r, layer.weight, layer.bias, relu=True)
        e_mean = e.view(b, n, -1).mean(dim=1)
        glob = products.linear(e_mean, w_glob, att0.bias)
        a = (z[:, h2:].view(b, n, a1) + glob.unsqueeze(1)).clamp_min_(0).view(rows, a1)
        att_inputs = [a]
        for layer in attention[1:-1]:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
            att_inputs.append(a)
        scores = products.linear(a, attention[-1].weight, attention[-1].bias).view(b, n)
        alpha = torch.softmax(scores, dim=1)
        r3 = r.view(b, n, -1)
        pooled = torch.bmm(alpha.unsqueeze(1), r3).squeeze(1)
        h = products.linear(pooled, mlp2[-1].weight, mlp2[-1].bias)
        a = torch.cat([states[:, 0, :ROBOT_STATE_DIM], h], dim=1)
        m_inputs = [a]
        for layer in mlp3[:-1]:
            a = products.linear(a, layer.weight, layer.bias, relu=True)
            m_inputs.append(a)
        value = products.linear(a, mlp3[-1].weight, mlp3[-1].bias)
        return SARLTrace(
            inputs, e, stacked, w_glob, r3, e_mean, att_inputs, alpha, pooled, m_inputs, value
        )

    def _linears(self, name: str) -> list[nn.Linear]:
        cache = self.__dict__.setdefault("_linear_cache", {})
        if name not in cache:
            cache[name] = [m for m in getattr(self, name) if isinstance(m, nn.Linear)]
        return cache[name]

    def attention_weights(self, states: torch.Tensor) -> torch.Tensor:
        """Softmax attention weights [..., N] over the humans of joint states [..., N, 13]."""
        with torch.no_grad():
            return self.forward(states, return_attention=True)[1]
