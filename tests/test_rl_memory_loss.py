"""Value targets by hand, the value loss, the replay memory, FlatSGD, imitation learning."""

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torch import nn

from socialzoo.envs import EnvConfig
from socialzoo.networks.cadrl import CADRLValueNet
from socialzoo.networks.sarl import SARLValueNet
from socialzoo.rl.episodes import discounted_returns, run_demonstrations
from socialzoo.rl.loss import ValueLoss
from socialzoo.rl.memory import ValueMemory
from socialzoo.rl.optim import FlatSGD

GAMMA_BAR = 0.9 ** 0.25


def _constant_net(value: float) -> CADRLValueNet:
    net = CADRLValueNet()
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.value_network[-1].bias.fill_(value)
    return net


def test_value_targets_by_hand():
    loss = ValueLoss(_constant_net(0.5), GAMMA_BAR)
    states = torch.randn(3, 1, 13)
    rewards = np.array([0.0, -0.0125, 1.0])
    targets = loss.episode_targets(states, rewards)
    expected = [0.0 + GAMMA_BAR * 0.5, -0.0125 + GAMMA_BAR * 0.5, 1.0]  # last: r alone
    assert torch.allclose(targets[:, 0], torch.tensor(expected, dtype=torch.float32))
    # at_sample: the same numbers from the stored transitions
    sample = ValueLoss(_constant_net(0.5), GAMMA_BAR, targets="at_sample")
    y = sample.batch_targets(torch.tensor([[0.0], [1.0]]), torch.randn(2, 1, 13),
                             torch.tensor([[False], [True]]))
    assert torch.allclose(y[:, 0], torch.tensor([GAMMA_BAR * 0.5, 1.0]))


def test_target_parameters_are_a_frozen_copy_until_updated():
    torch.manual_seed(0)
    net = SARLValueNet()
    loss = ValueLoss(net, GAMMA_BAR)
    s = torch.randn(4, 5, 13)
    before = loss.target_value(s)
    with torch.no_grad():
        next(net.parameters()).add_(1.0)
    assert torch.equal(loss.target_value(s), before)
    assert not torch.allclose(net(s), before)  # the network itself moved on
    loss.update_target()
    assert torch.equal(loss.target_value(s), net(s).detach())
    assert all(not p.requires_grad for p in loss.target_value_network_params.values(True, True))
    # the optimizer's parameters stay the network's own (torchrl's functional conversion)
    assert [n for n, _ in loss.named_parameters()] == \
        [f"value_network_params.{n}" for n, _ in net.named_parameters()]


def test_target_weights_round_trip_and_name_a_mismatch():
    torch.manual_seed(2)
    net = SARLValueNet()
    loss = ValueLoss(net, GAMMA_BAR)
    stored = loss.target_state_dict()
    assert set(stored) == set(net.state_dict())  # last.pt's target_weights keep their names
    s = torch.randn(3, 5, 13)
    before = loss.target_value(s)
    with torch.no_grad():
        next(net.parameters()).add_(1.0)
    loss.update_target()
    loss.load_target_state_dict(stored)
    assert torch.equal(loss.target_value(s), before)
    with pytest.raises(KeyError, match="do not match"):
        loss.load_target_state_dict({**stored, "extra.weight": torch.zeros(1)})


def test_loss_module_forward_is_the_mse():
    torch.manual_seed(1)
    net = SARLValueNet()
    loss = ValueLoss(net, GAMMA_BAR)
    td = TensorDict({"state": torch.randn(6, 5, 13), "value": torch.randn(6, 1)}, [6])
    out = loss(td)
    manual = ((net(td["state"]) - td["value"]) ** 2).mean()
    assert torch.allclose(out["loss_value"], manual)
    with pytest.raises(ValueError, match="targets"):
        ValueLoss(net, GAMMA_BAR, targets="later")


def test_loss_keys_are_settable_the_torchrl_way():
    torch.manual_seed(2)
    net = CADRLValueNet()
    loss = ValueLoss(net, GAMMA_BAR, targets="at_sample")
    loss.set_keys(state=("robot", "joint"), next_state="s_next", reward="r", terminal="done")
    td = TensorDict({("robot", "joint"): torch.randn(4, 1, 13), "s_next": torch.randn(4, 1, 13),
                     "r": torch.randn(4, 1), "done": torch.tensor([[True], [False]] * 2)}, [4])
    target = td["r"] + GAMMA_BAR * (~td["done"]).float() * net(td["s_next"]).detach()
    manual = ((net(td["robot", "joint"]) - target) ** 2).mean()
    assert torch.allclose(loss(td)["loss_value"], manual)
    with pytest.raises(ValueError, match="not an accepted tensordict key"):
        loss.set_keys(action="a")
    loss.set_keys(state=None)  # back to the default
    assert loss.tensor_keys.state == "state"


def test_memory_ring_sampling_and_checkpoint():
    memory = ValueMemory(capacity=5, generator=torch.Generator().manual_seed(3))
    for start in (0, 4):
        values = torch.arange(start, start + 4, dtype=torch.float32)[:, None]
        memory.extend(TensorDict({"state": torch.zeros(4, 2, 13), "value": values}, [4]))
    assert len(memory) == 5
    stored = sorted(memory.buffer.storage.get(torch.arange(5))["value"][:, 0].tolist())
    assert stored == [3.0, 4.0, 5.0, 6.0, 7.0]  # the oldest three were overwritten
    batches = memory.sample(3, 4)
    assert batches.batch_size == (3, 4) and batches["state"].shape == (3, 4, 2, 13)
    index = torch.tensor([4, 0, 0, 2])
    fast, generic = memory.gather(index), memory.buffer.storage.get(index)
    assert torch.equal(fast["value"], generic["value"])
    assert torch.equal(fast["state"], generic["state"])
    state = memory.state_dict()
    a = memory.sample(2, 4)["value"]
    restored = ValueMemory(capacity=5)
    restored.load_state_dict(state)
    assert torch.equal(restored.sample(2, 4)["value"], a)
    # writing continues at the same ring position
    for m in (memory, restored):
        m.extend(TensorDict({"state": torch.zeros(1, 2, 13), "value": torch.full((1, 1), 9.)},
                            [1]))
    assert torch.equal(memory.buffer.storage.get(torch.arange(5))["value"],
                       restored.buffer.storage.get(torch.arange(5))["value"])
    epoch = restored.epoch(2)
    assert [b.batch_size[0] for b in epoch] == [2, 2, 1]


def test_flat_sgd_equals_torch_sgd():
    torch.manual_seed(2)
    a, b = SARLValueNet(), SARLValueNet()
    b.load_state_dict(a.state_dict())
    flat = FlatSGD(a, lr=0.01, momentum=0.9)
    ref = torch.optim.SGD(b.parameters(), lr=0.01, momentum=0.9)
    for _ in range(4):
        x, y = torch.randn(8, 5, 13), torch.randn(8, 1)
        flat.zero_grad()
        nn.functional.mse_loss(a(x), y).backward()
        flat.step()
        ref.zero_grad()
        nn.functional.mse_loss(b(x), y).backward()
        ref.step()
    for pa, pb in zip(a.parameters(), b.parameters(), strict=True):
        assert torch.allclose(pa, pb, atol=1e-6)
    restored = FlatSGD(SARLValueNet(), lr=0.5)
    restored.load_state_dict(flat.state_dict())
    assert restored.lr == 0.01 and torch.equal(restored.buffer, flat.buffer)


def test_discounted_returns_by_hand():
    r = np.array([0.0, -0.01, 1.0])
    assert np.allclose(discounted_returns(r, 0.5), [-0.005 + 0.25, -0.01 + 0.5, 1.0])


def test_imitation_lowers_the_loss_on_a_tiny_demo_set():
    cfg = EnvConfig(scenario="cc", human_model="sfm", n_humans=1, robot_visible=False,
                    reward_mode="lookahead", action_type="discrete", time_limit=25.0)
    demos = run_demonstrations(cfg, [0, 1, 3], seed=0, slots=2)
    assert [d.index for d in demos] == [0, 1, 3]
    assert all(d.outcome == "success" for d in demos)  # the model-driven robot gets there
    states = torch.cat([d.states for d in demos])
    values = torch.cat([torch.as_tensor(discounted_returns(d.rewards, cfg.discount),
                                        dtype=torch.float32) for d in demos])[:, None]
    assert torch.isclose(values[len(demos[0].states) - 1, 0], torch.tensor(1.0))
    memory = ValueMemory(capacity=10_000, generator=torch.Generator().manual_seed(0))
    memory.extend(TensorDict({"state": states, "value": values}, [len(states)]))
    torch.manual_seed(0)
    net = SARLValueNet()
    loss = ValueLoss(net, cfg.discount)
    with torch.no_grad():
        before = loss.value_loss(states, values).item()
    opt = FlatSGD(net, lr=0.01, momentum=0.9)
    for _ in range(15):
        for batch in memory.epoch(100):
            opt.zero_grad()
            loss.value_loss(batch["state"], batch["value"]).backward()
            opt.step()
    with torch.no_grad():
        after = loss.value_loss(states, values).item()
    assert after < 0.5 * before
