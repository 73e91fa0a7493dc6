"""The hand-written SARL loss gradient and the no-grad fast forward against autograd."""

import pytest
import torch

from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.joint_state import JOINT_STATE_DIM
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.rl.fused import SARLLossGrad, fused_loss_grad
from socialzoo.rl.loss import ValueLoss
from socialzoo.rl.optim import FlatSGD

DIMS = [
    {},  # the reference architecture
    {"mlp1_dims": (20,), "attention_dims": (8, 1), "mlp3_dims": (1,)},
    {"mlp1_dims": (10, 12, 14), "mlp2_dims": (9, 5), "attention_dims": (8, 9, 7, 1),
     "mlp3_dims": (11, 1)},
]


def _autograd_grad(net, states, target):
    net.zero_grad()
    loss = torch.nn.functional.mse_loss(net.forward_reference(states), target)
    loss.backward()
    return loss.detach(), torch.cat([p.grad.flatten() for p in net.parameters()])


@pytest.mark.parametrize("dims", DIMS)
@pytest.mark.parametrize("n_humans", [1, 5])
def test_fused_gradient_equals_autograd(dims, n_humans):
    torch.manual_seed(n_humans)
    net = SARLValueNet(**dims)
    states = torch.randn(7, n_humans, JOINT_STATE_DIM)
    target = torch.randn(7, 1)
    loss_ref, grad_ref = _autograd_grad(net, states, target)
    net.zero_grad()
    loss = SARLLossGrad(net)(states, target)
    grad = torch.cat([p.grad.flatten() for p in net.parameters()])
    assert torch.allclose(loss, loss_ref, rtol=1e-6)
    assert torch.allclose(grad, grad_ref, rtol=1e-4, atol=1e-6 * grad_ref.abs().max().item())
    assert not any(p.grad is None for p in net.parameters())


def test_fused_gradient_accumulates_like_backward():
    torch.manual_seed(0)
    net = SARLValueNet()
    opt = FlatSGD(net, lr=0.01)
    states, target = torch.randn(4, 3, JOINT_STATE_DIM), torch.randn(4, 1)
    fused = SARLLossGrad(net)
    opt.zero_grad()
    fused(states, target)
    once = opt.grad.clone()
    fused(states, target)  # no zero_grad in between: the gradient doubles, as backward()
    assert torch.allclose(opt.grad, 2 * once, rtol=1e-6)


def test_value_loss_uses_fused_path_with_same_training_result():
    torch.manual_seed(1)
    states, target = torch.randn(20, 5, JOINT_STATE_DIM), torch.randn(20, 1)
    weights = []
    for fused in (True, False):
        torch.manual_seed(2)
        net = SARLValueNet()
        loss = ValueLoss(net, discount=0.9)
        if not fused:
            loss._fused = None
        opt = FlatSGD(net, lr=0.01, momentum=0.9)
        for _ in range(5):
            opt.zero_grad()
            loss.loss_and_grad(states, target)
            opt.step()
        weights.append(opt.flat.clone())
    assert torch.allclose(weights[0], weights[1], atol=1e-6)


def test_fused_covers_sarl_only():
    assert fused_loss_grad(CADRLValueNet()) is None
    assert fused_loss_grad(SARLValueNet(mlp2_dims=(20, 10, 5))) is None  # 3-layer mlp2
    assert isinstance(fused_loss_grad(SARLValueNet()), SARLLossGrad)


@pytest.mark.parametrize("dims", DIMS + [{"mlp2_dims": (20, 10, 5)}])
def test_no_grad_forward_equals_reference(dims):
    torch.manual_seed(4)
    net = SARLValueNet(**dims)
    states = torch.randn(3, 81, 5, JOINT_STATE_DIM)  # the look-ahead's [B, A, N, 13]
    with torch.no_grad():
        fast, w_fast = net(states, return_attention=True)
        ref, w_ref = net.forward_reference(states, return_attention=True)
    assert fast.shape == (3, 81, 1) and w_fast.shape == (3, 81, 5)
    assert torch.allclose(fast, ref, atol=1e-5)
    assert torch.allclose(w_fast, w_ref, atol=1e-6)
    with torch.inference_mode():
        assert torch.allclose(net(states), ref, atol=1e-5)


@pytest.mark.parametrize("dims", DIMS + [{"mlp2_dims": (20, 10, 5)}])
@pytest.mark.parametrize("shape", [(1, 1), (81, 5), (162, 25)])
def test_lean_inference_equals_the_training_trace(dims, shape):
    torch.manual_seed(5)
    net = SARLValueNet(**dims)
    states = torch.randn(*shape, JOINT_STATE_DIM)
    with torch.no_grad():
        trace = net.trace(states)
        value, alpha = net.infer(states)
    torch.testing.assert_close(value, trace.value, rtol=1e-6, atol=1e-7)
    torch.testing.assert_close(alpha, trace.alpha, rtol=1e-6, atol=1e-7)
    with torch.no_grad():  # infer builds its stacked weight from the current parameters
        net.mlp2[0].bias.add_(1.0)
        moved = net.infer(states)[0]
    assert not torch.allclose(moved, value)
    torch.testing.assert_close(moved, net.forward_reference(states).detach(), atol=1e-5,
                               rtol=1e-5)


def test_flush_denormals_is_scoped_and_nestable():
    from socialzoo.networks.numerics import flush_denormals

    tiny = torch.tensor([1e-39], dtype=torch.float32)  # a float32 denormal
    assert tiny.item() != 0.0
    with flush_denormals():
        with flush_denormals():
            assert (tiny * 1.0).item() == 0.0
        assert (tiny * 1.0).item() == 0.0  # still inside the outer block
    assert (tiny * 1.0).item() != 0.0
