"""The SARL value loss and its gradient written out by hand (the learner's hot path).

The reference schedule is a million optimizer batches; on a CPU each is a few milliseconds
of small matrix products, and autograd's bookkeeping (saving inputs, ReLU masks as
boolean tensors, one node per operation) costs a large share on top. :class:`SARLLossGrad`
evaluates the MSE value loss of a :class:`~socialzoo.networks.sarl.SARLValueNet` by its
:meth:`~socialzoo.networks.sarl.SARLValueNet.trace` (the fast forward, keeping its
intermediates) and back-propagates through it with plain tensor operations under
``no_grad``:

* a ReLU's derivative is applied as a multiplication by ``sign(output)`` (0 or 1, since
  the output is non-negative), which is several times cheaper here than a boolean mask;
* weight gradients are accumulated in place (``addmm_``) and bias gradients as one
  matrix-vector product each, so the parameters' ``.grad`` are updated exactly as
  ``loss.backward()`` would (accumulating);
* no input gradient is formed for the first layer.

The result equals autograd's to float32 round-off (tested); :func:`fused_loss_grad`
returns ``None`` for networks it does not cover, and callers fall back to autograd.

:func:`~socialzoo.networks.numerics.flush_denormals` (float32 denormals flushed to zero) is
the other half of the speed.
"""

from __future__ import annotations

import torch
from torch import nn

from socialzoo.networks.joint_state import ROBOT_STATE_DIM
from socialzoo.networks.numerics import flush_denormals  # noqa: F401  (the earlier layout)
from socialzoo.networks.sarl import SARLValueNet


class SARLLossGrad:
    """MSE value loss of a SARL network and its gradient, accumulated into ``.grad``.

    Call with joint states [B, N, 13] and targets [B, 1]; returns the (detached) loss.
    Parameters without a ``.grad`` get a zero one first (as ``backward()`` creates them).
    """

    def __init__(self, network: SARLValueNet) -> None:
        self.network = network
        self.mlp1, self.mlp2 = network._linears("mlp1"), network._linears("mlp2")
        self.attention, self.mlp3 = network._linears("attention"), network._linears("mlp3")
        if len(self.mlp2) != 2:
            raise ValueError("SARLLossGrad covers an mlp2 of exactly two layers")
        self.embed = network.embed_dim
        self.params = list(network.parameters())
        self._ones: torch.Tensor | None = None

    def _ones_of(self, n: int, like: torch.Tensor) -> torch.Tensor:
        if self._ones is None or self._ones.shape[0] < n or self._ones.dtype != like.dtype \
                or self._ones.device != like.device:
            self._ones = torch.ones(max(n, 1), dtype=like.dtype, device=like.device)
        return self._ones[:n]

    @torch.no_grad()
    def __call__(self, states: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        if any(p.grad is None for p in self.params):
            for p in self.params:
                if p.grad is None:
                    p.grad = torch.zeros_like(p)
        b, n, _ = states.shape
        rows = b * n
        t = self.network.trace(states)  # the forward pass, keeping its intermediates
        ones = self._ones_of(rows, states)

        def grad_linear(layer: nn.Linear, dz: torch.Tensor, inp: torch.Tensor) -> None:
            layer.weight.grad.addmm_(dz.t(), inp)
            layer.bias.grad.addmv_(dz.t(), ones[:dz.shape[0]])

        diff = t.value - target
        loss = diff.square().mean()
        first2, last2 = self.mlp2
        att0 = self.attention[0]
        h2, a1, embed = first2.out_features, att0.out_features, self.embed
        dz = diff.mul_(2.0 / diff.numel())
        for i in range(len(self.mlp3) - 1, -1, -1):
            layer, inp = self.mlp3[i], t.m_inputs[i]
            grad_linear(layer, dz, inp)
            d_in = torch.mm(dz, layer.weight)
            dz = d_in.mul_(inp.sign()) if i else d_in
        dh = dz[:, ROBOT_STATE_DIM:]
        grad_linear(last2, dh, t.pooled)
        d_pooled = torch.mm(dh, last2.weight)  # [B, H2]
        alpha = t.alpha
        d_alpha = torch.bmm(t.pairwise, d_pooled.unsqueeze(2)).squeeze(2)  # [B, N]
        dz = (alpha * (d_alpha - (alpha * d_alpha).sum(dim=1, keepdim=True))).view(rows, 1)
        for j in range(len(self.attention) - 1, 0, -1):
            layer, inp = self.attention[j], t.att_inputs[j - 1]
            grad_linear(layer, dz, inp)
            dz = torch.mm(dz, layer.weight).mul_(inp.sign())
        dz_att = dz  # [R, A1]
        d_glob = dz_att.view(b, n, a1).sum(dim=1)  # [B, A1]
        att0.bias.grad.add_(d_glob.sum(dim=0))
        att0.weight.grad[:, embed:].addmm_(d_glob.t(), t.embedding_mean)
        dz_r = (alpha.unsqueeze(2) * d_pooled.unsqueeze(1)).view(rows, h2)
        dz_r.mul_(t.pairwise.view(rows, h2).sign())
        first2.bias.grad.addmv_(dz_r.t(), ones)
        dz_all = torch.cat([dz_r, dz_att], dim=1)  # [R, H2 + A1]
        d_stacked = torch.mm(dz_all.t(), t.embedding)
        first2.weight.grad.add_(d_stacked[:h2])
        att0.weight.grad[:, :embed].add_(d_stacked[h2:])
        de = torch.mm(dz_all, t.stacked).view(b, n, -1)
        de.add_(torch.mm(d_glob, t.w_glob).unsqueeze(1), alpha=1.0 / n)
        dz = de.view(rows, -1).mul_(t.embedding.sign())
        for i in range(len(self.mlp1) - 1, -1, -1):
            layer, inp = self.mlp1[i], t.inputs[i]
            grad_linear(layer, dz, inp)
            if i:
                dz = torch.mm(dz, layer.weight).mul_(inp.sign())
        return loss


def fused_loss_grad(network: nn.Module) -> SARLLossGrad | None:
    """The hand-written loss-and-gradient of ``network``, or ``None`` (use autograd)."""
    if isinstance(network, SARLValueNet):
        try:
            return SARLLossGrad(network)
        except ValueError:
            return None
    return None
