"""Joint state, CADRL and SARL value networks: shapes, hand-computed values, invariances."""

import math

import numpy as np
import pytest
import torch

from socialzoo.envs.core import AGENT_FEATURES, ROBOT_FEATURES
from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.joint_state import (
    JOINT_STATE_DIM,
    joint_state,
    lookahead_joint_states,
    rotated_joint_state,
)
from socialzoo.networks.lstm_rl import LSTMRLValueNet
from socialzoo.networks.sarl import SARLValueNet


def _obs(robot=None, humans=None):
    r = torch.zeros(len(ROBOT_FEATURES))
    values = {"px": 0.0, "py": 0.0, "vx": 0.5, "vy": 0.0, "gx": 0.0, "gy": 5.0, "radius": 0.3,
              "v_max": 1.0, "heading": 0.0, **(robot or {})}
    for k, v in values.items():
        r[ROBOT_FEATURES.index(k)] = v
    rows = []
    for h in humans or [{}]:
        row = torch.zeros(len(AGENT_FEATURES))
        for k, v in {"px": 1.0, "py": 0.0, "vx": 0.0, "vy": -1.0, "radius": 0.4, **h}.items():
            row[AGENT_FEATURES.index(k)] = v
        rows.append(row)
    return r, torch.stack(rows)


def test_joint_state_by_hand():
    # goal straight up: the rotated x axis is world +y, the rotated y axis world -x
    robot, humans = _obs()
    s = joint_state(robot, humans)
    assert s.shape == (1, JOINT_STATE_DIM)
    expected = [5.0, 1.0, 0.0, 0.3, 0.0, -0.5,          # d_goal, v_max, theta, r, vx', vy'
                0.0, -1.0, -1.0, 0.0, 0.4, 1.0, 0.7]     # px', py', vx', vy', r_h, d, r+r_h
    assert torch.allclose(s[0], torch.tensor(expected), atol=1e-6)


def test_joint_state_batched_matches_single():
    gen = torch.Generator().manual_seed(0)
    robots = torch.randn(4, 3, len(ROBOT_FEATURES), generator=gen)
    humans = torch.randn(4, 3, 6, len(AGENT_FEATURES), generator=gen)
    batched = joint_state(robots, humans)
    assert batched.shape == (4, 3, 6, JOINT_STATE_DIM)
    assert torch.allclose(batched[2, 1], joint_state(robots[2, 1], humans[2, 1]))


def test_compiled_lookahead_states_equal_torch():
    rng = np.random.default_rng(1)
    b, a, n = 3, 7, 4
    pos, goal = rng.normal(size=(b, 2)) * 3, rng.normal(size=(b, 2)) * 3
    radius, vmax = np.full(b, 0.3), np.full(b, 1.0)
    actions = rng.normal(size=(a, 2))
    hp, hv, hr = rng.normal(size=(b, n, 2)) * 3, rng.normal(size=(b, n, 2)), np.full((b, n), 0.3)
    fast = lookahead_joint_states(pos, goal, radius, vmax, actions, 0.25, hp, hv, hr)
    t = torch.as_tensor
    nxt = t(pos)[:, None] + t(actions)[None] * 0.25
    ref = rotated_joint_state(nxt, t(actions)[None].expand_as(nxt), t(goal)[:, None],
                              t(radius)[:, None], t(vmax)[:, None], t(hp)[:, None],
                              t(hv)[:, None], t(hr)[:, None])
    assert fast.shape == (b, a, n, JOINT_STATE_DIM)
    assert torch.allclose(fast.double(), ref, atol=1e-5)


@pytest.mark.parametrize("net_cls", [CADRLValueNet, SARLValueNet, LSTMRLValueNet])
def test_value_shapes(net_cls):
    torch.manual_seed(0)
    net = net_cls()
    assert net(torch.randn(7, 5, JOINT_STATE_DIM)).shape == (7, 1)
    assert net(torch.randn(2, 81, 3, JOINT_STATE_DIM)).shape == (2, 81, 1)
    assert net(torch.randn(4, 1, JOINT_STATE_DIM)).shape == (4, 1)


@pytest.mark.parametrize("net_cls", [CADRLValueNet, SARLValueNet, LSTMRLValueNet])
def test_permutation_invariance(net_cls):
    torch.manual_seed(1)
    net = net_cls()
    robot, humans = _obs(humans=[{"px": 1.0}, {"px": -2.0, "py": 3.0}, {"px": 0.5, "py": 1.5},
                                 {"px": 4.0, "vx": 0.7}])
    s = joint_state(robot, humans)
    perm = torch.tensor([2, 0, 3, 1])
    with torch.no_grad():
        assert torch.allclose(net(s), net(s[perm]), atol=1e-6)


def test_cadrl_is_min_over_pairs():
    torch.manual_seed(2)
    net = CADRLValueNet()
    s = torch.randn(3, 4, JOINT_STATE_DIM)
    with torch.no_grad():
        pair = net.value_network(s)[..., 0]
        assert torch.allclose(net(s)[..., 0], pair.min(dim=-1).values)


def test_sarl_fast_forward_equals_reference_and_attention():
    torch.manual_seed(3)
    net = SARLValueNet()
    s = torch.randn(10, 5, JOINT_STATE_DIM)
    fast, w_fast = net(s, return_attention=True)
    ref, w_ref = net.forward_reference(s, return_attention=True)
    assert torch.allclose(fast, ref, atol=1e-5)
    assert torch.allclose(w_fast, w_ref, atol=1e-6)
    assert torch.allclose(w_fast.sum(-1), torch.ones(10))
    # the same gradients through both evaluation orders
    y = torch.randn(10, 1)
    grads = []
    for f in (net.forward, net.forward_reference):
        net.zero_grad()
        torch.nn.functional.mse_loss(f(s), y).backward()
        grads.append(torch.cat([p.grad.flatten() for p in net.parameters()]))
    assert torch.allclose(grads[0], grads[1], atol=1e-6)
    # the reference architecture: layer sizes as in the spec
    sizes = [tuple(p.shape) for name, p in net.named_parameters() if name.endswith("weight")]
    assert sizes == [(150, 13), (100, 150), (100, 100), (50, 100), (100, 200), (100, 100),
                     (1, 100), (150, 56), (100, 150), (100, 100), (1, 100)]
    assert math.isclose(net.attention_weights(s[:1]).sum().item(), 1.0, rel_tol=1e-6)


def test_bad_dims_rejected():
    with pytest.raises(ValueError, match="end"):
        CADRLValueNet(mlp_dims=(10, 5))
    with pytest.raises(ValueError, match="end in 1"):
        SARLValueNet(mlp3_dims=(10, 2))
