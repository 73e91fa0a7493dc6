"""LSTM-RL: the networks (sort order, padding, heads) and the actor-critic learner."""

import copy
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from socialzoo.envs import EnvConfig, SocialNavCore
from socialzoo.envs.robot import discrete_action_set
from socialzoo.networks.checkpoint import build_network
from socialzoo.networks.joint_state import JOINT_STATE_DIM, ROBOT_STATE_DIM, joint_state
from socialzoo.networks.lstm_rl import (
    DISTANCE_INDEX,
    RADIUS_INDEX,
    LSTMRLActorCritic,
    LSTMRLValueNet,
    padded_joint_state,
)
from socialzoo.policies import make_policy
from socialzoo.policies.learned_ac import nearest_action, world_velocity
from socialzoo.rl.actor_critic import (
    ActorCriticLearner,
    ActorCriticSettings,
    demonstration_velocities,
    imitation_data,
)
from socialzoo.rl.episodes import run_demonstrations
from socialzoo.rl.optim import FlatSGD

ROOT = Path(__file__).resolve().parents[1]
TRAIN_ENV = {"reward_mode": "lookahead", "robot_visible": False, "human_dt": 0.05}


def _states(n: int, batch=(), seed: int = 0) -> torch.Tensor:
    """Random joint states with distinct distances and positive radii."""
    gen = torch.Generator().manual_seed(seed)
    s = torch.randn(*batch, n, JOINT_STATE_DIM, generator=gen)
    s[..., :ROBOT_STATE_DIM] = s[..., :1, :ROBOT_STATE_DIM]  # one robot per state
    s[..., RADIUS_INDEX] = 0.3
    s[..., DISTANCE_INDEX] = torch.rand(*batch, n, generator=gen) * 8 + 0.5
    return s


def _reference_value(net: LSTMRLValueNet, state: torch.Tensor) -> torch.Tensor:
    """One state [N, 13]: humans sorted in Python by decreasing distance, plain LSTM."""
    order = sorted(range(state.shape[0]), key=lambda i: -float(state[i, DISTANCE_INDEX]))
    _, (h, _) = net.trunk.lstm(state[order][None])
    return net.trunk.mlp(torch.cat([state[0, :ROBOT_STATE_DIM], h[-1, 0]]))


# -- networks -------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 5, 25])
def test_shapes_of_both_networks(n):
    torch.manual_seed(0)
    value_net, ac = LSTMRLValueNet(), LSTMRLActorCritic()
    assert value_net(_states(n, (7,))).shape == (7, 1)
    assert value_net(_states(n, (2, 81))).shape == (2, 81, 1)
    logits, value = ac(_states(n, (3, 4)))
    assert logits.shape == (3, 4, 81) and value.shape == (3, 4, 1)
    probs = ac.probabilities(_states(n, (6,)))
    assert torch.allclose(probs.sum(-1), torch.ones(6), atol=1e-6) and (probs >= 0).all()
    sizes = [tuple(p.shape) for name, p in value_net.named_parameters()
             if name.endswith("weight") or "weight_" in name]
    assert sizes == [(200, 13), (200, 50), (150, 56), (100, 150), (100, 100), (1, 100)]


def test_the_sort_order_is_applied():
    torch.manual_seed(1)
    net = LSTMRLValueNet()
    s = _states(5, (8,), seed=2)
    with torch.no_grad():
        out = net(s)
        for b in range(8):  # equals the LSTM over the humans in decreasing distance
            assert torch.allclose(out[b], _reference_value(net, s[b]), atol=1e-6)
        # relabelling the humans changes nothing
        perm = torch.tensor([3, 0, 4, 1, 2])
        assert torch.equal(net(s[:, perm]), out)
        # exchanging which human is closest (their distances, nothing else) changes V
        swapped = s.clone()
        d = swapped[..., DISTANCE_INDEX]
        near, far = d.argmin(-1), d.argmax(-1)
        rows = torch.arange(8)
        d[rows, near], d[rows, far] = s[rows, far, DISTANCE_INDEX], s[rows, near, DISTANCE_INDEX]
        assert not torch.allclose(net(swapped), out, atol=1e-4)


def test_padding_rows_are_not_humans_and_no_humans_gives_a_zero_hidden_state():
    torch.manual_seed(3)
    net = LSTMRLActorCritic()
    s = _states(3, (4,), seed=4)
    pad = s[:, :1].clone()
    pad[..., ROBOT_STATE_DIM:] = 0.0
    # states 0-1: 3 humans + 1 padding row; states 2-3: 2 humans with padding between
    mixed = torch.cat([torch.cat([s[:2], pad[:2]], dim=1),
                       torch.cat([s[2:, :1], pad[2:], s[2:, 1:2], pad[2:]], dim=1)])
    with torch.no_grad():
        enc = net.trunk.crowd_encoding(mixed)
        assert torch.allclose(enc[:2], net.trunk.crowd_encoding(s[:2]), atol=1e-6)
        assert torch.allclose(enc[2:], net.trunk.crowd_encoding(s[2:, :2]), atol=1e-6)
        assert torch.equal(net.trunk.crowd_encoding(pad), torch.zeros(4, 50))
    # an empty crowd: one padding row with the robot features of the joint state
    robot = torch.tensor([[0.0, 0.0, 0.5, 0.0, 0.0, 5.0, 0.3, 1.0, 0.0]])
    human = torch.tensor([[[1.0, 0.0, 0.0, -1.0, 0.4, 0.0, 0.0]]])
    empty = padded_joint_state(robot, human[:, :0])
    assert empty.shape == (1, 1, JOINT_STATE_DIM)
    assert torch.equal(empty[..., :ROBOT_STATE_DIM], joint_state(robot, human)[..., :6])
    assert torch.equal(empty[..., ROBOT_STATE_DIM:], torch.zeros(1, 1, 7))
    assert torch.equal(padded_joint_state(robot, human), joint_state(robot, human))
    assert net(empty)[0].shape == (1, 81)


def test_bad_dims_and_inputs_rejected():
    with pytest.raises(ValueError, match="end in 1"):
        LSTMRLValueNet(mlp_dims=(10, 2))
    with pytest.raises(ValueError, match="lstm_hidden_dim"):
        LSTMRLActorCritic(lstm_hidden_dim=0)
    with pytest.raises(ValueError, match="positive widths"):
        LSTMRLActorCritic(mlp_dims=())
    with pytest.raises(ValueError, match=r"\[\.\.\., N, 13\]"):
        LSTMRLValueNet()(torch.zeros(3, 5, 12))
    with pytest.raises(ValueError, match="padded_joint_state"):
        LSTMRLValueNet()(torch.zeros(3, 0, 13))
    with pytest.raises(ValueError, match="clip_epsilon"):
        ActorCriticLearner(LSTMRLActorCritic(), EnvConfig(),
                           ActorCriticSettings(clip_epsilon=0.0))
    with pytest.raises(ValueError, match="LSTMRLActorCritic"):
        ActorCriticLearner(LSTMRLValueNet(), EnvConfig())


def test_value_net_trains_with_the_value_based_stack():
    """FlatSGD (flat parameter storage) drives the LSTM as torch's SGD does."""
    torch.manual_seed(11)
    a = LSTMRLValueNet()
    b = copy.deepcopy(a)
    flat, ref = FlatSGD(a, 0.01, 0.9), torch.optim.SGD(b.parameters(), lr=0.01, momentum=0.9)
    x, y = _states(5, (32,)), torch.randn(32, 1)
    for _ in range(3):
        for net, opt in ((a, flat), (b, ref)):
            opt.zero_grad()
            torch.nn.functional.mse_loss(net(x), y).backward()
            opt.step()
    assert torch.allclose(a(x), b(x), atol=1e-6)


def test_networks_registered_with_their_configs():
    for name, cls in (("lstm_rl", LSTMRLActorCritic), ("lstm_rl_value", LSTMRLValueNet)):
        conf = yaml.safe_load((ROOT / "conf" / "policy" / f"{name}.yaml").read_text())
        assert conf["name"] == name and conf["training_humans"] == 5
        net = build_network({"kind": name, "dims": conf["network"]})
        assert isinstance(net, cls) and net.kind == name
    small = build_network({"kind": "lstm_rl", "dims": {"lstm_hidden_dim": 8, "mlp_dims": [16]}})
    assert small(_states(2, (3,)))[0].shape == (3, 81)


def test_learned_policies_act():
    torch.manual_seed(5)
    cfg = EnvConfig(scenario="cc", n_humans=3)
    core = SocialNavCore(cfg)
    core.reset(0, seed=1)
    robot, humans = core.robot_observation()
    obs = {"robot": robot[0], "humans": humans[0]}
    ac = make_policy("lstm_rl", network=LSTMRLActorCritic())
    ac.reset(cfg)
    best = int(np.argmax(ac.probabilities(obs)))
    assert np.allclose(ac.act(obs), world_velocity(robot[0], np.int64(best), 1.0))
    value = make_policy("lstm_rl_value", network=LSTMRLValueNet())
    value.reset(cfg.replace(action_type="discrete"))
    assert 0 <= int(value.act(obs)) < 81
    with pytest.raises(ValueError, match="checkpoint"):
        make_policy("lstm_rl")


# -- actor-critic ---------------------------------------------------------------------------


def test_actions_live_in_the_goal_frame():
    # goal straight up (+y): goal-frame action 5 (full speed, angle 0) is world (0, 1)
    robot = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 5.0, 0.3, 1.0, 0.0])
    assert np.allclose(world_velocity(robot, np.int64(5), 1.0), [0.0, 1.0])
    assert nearest_action(torch.tensor([[0.98, 0.01], [0.0, 0.0]]), 1.0).tolist() == [5, 0]


def test_torchrl_actor_is_greedy_when_deterministic():
    torch.manual_seed(6)
    learner = ActorCriticLearner(LSTMRLActorCritic(), EnvConfig(n_humans=2))
    td = TensorDict({"joint_state": _states(2, (16,))}, [16])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        greedy = learner.actor(td.clone())
    assert torch.equal(greedy["action"], greedy["logits"].argmax(-1))
    sampled = learner.actor(td.clone())
    expected = torch.log_softmax(sampled["logits"], -1).gather(-1, sampled["action"][:, None])
    assert torch.allclose(sampled["sample_log_prob"], expected[:, 0], atol=1e-6)
    assert torch.allclose(learner.critic(td.clone())["state_value"],
                          learner.network.value(td["joint_state"]), atol=1e-6)


@pytest.fixture(scope="module")
def rollout_learner():
    torch.manual_seed(7)
    cfg = EnvConfig(scenario="cc", n_humans=2, time_limit=15.0, **TRAIN_ENV)
    learner = ActorCriticLearner(LSTMRLActorCritic(), cfg,
                                 ActorCriticSettings(slots=3, minibatch_size=64, epochs=1))
    return learner, learner.collect(range(4))


def test_rollout_layout_and_reproducible_episodes(rollout_learner):
    learner, ro = rollout_learner
    d = ro.data
    assert [e["index"] for e in ro.episodes] == [0, 1, 2, 3]
    assert sum(e["steps"] for e in ro.episodes) == d.shape[0]
    ends = torch.nonzero(d["next", "done"][:, 0])[:, 0]
    assert ends.tolist() == (np.cumsum([e["steps"] for e in ro.episodes]) - 1).tolist()
    assert torch.equal(d["episode"][ends], torch.arange(4))
    timeout = torch.tensor([e["outcome"] == "timeout" for e in ro.episodes])
    assert torch.equal(d["next", "truncated"][ends, 0], timeout)
    # next state of step t is the state of step t + 1 within an episode
    inner = torch.ones(d.shape[0], dtype=torch.bool)
    inner[ends] = False
    assert torch.equal(d["next", "joint_state"][inner], d["joint_state"][1:][inner[:-1]])
    # an episode is the same alone as among others (its own seed and sampling stream)
    alone = learner.collect([2])
    mine = d["episode"] == 2
    assert torch.equal(alone.data["action"], d["action"][mine])
    assert torch.allclose(alone.data["joint_state"], d["joint_state"][mine])
    # the demonstrator-velocity read-back recovers the actions taken
    states, actions = d["joint_state"][mine], d["action"][mine]
    velocity = demonstration_velocities(states, learner.config.robot_step)
    expected = torch.as_tensor(discrete_action_set(1.0))[actions[:-1]]
    assert torch.allclose(velocity, expected, atol=1e-5)


def test_gae_by_hand_on_a_rollout(rollout_learner):
    learner, ro = rollout_learner
    d = ro.data.clone()
    with torch.no_grad():
        learner.advantage(d)
        v = learner.network.value(d["joint_state"])[:, 0].double()
        v_next = learner.network.value(d["next", "joint_state"])[:, 0].double()
    r = d["next", "reward"][:, 0].double()
    term = d["next", "terminated"][:, 0].double()
    done = d["next", "done"][:, 0].double()
    gamma, lmbda = learner.config.discount, learner.settings.gae_lambda
    adv, acc = torch.zeros_like(r), 0.0
    for t in reversed(range(r.shape[0])):
        delta = r[t] + gamma * (1 - term[t]) * v_next[t] - v[t]
        acc = delta + gamma * lmbda * (1 - done[t]) * acc
        adv[t] = acc
    assert torch.allclose(d["advantage"][:, 0].double(), adv, atol=1e-5)
    assert torch.allclose(d["value_target"][:, 0].double(), adv + v, atol=1e-5)


def test_update_and_state_dict_round_trip(rollout_learner):
    _, ro = rollout_learner
    cfg = rollout_learner[0].config
    settings = ActorCriticSettings(slots=3, minibatch_size=64, epochs=1)
    torch.manual_seed(8)
    a = ActorCriticLearner(LSTMRLActorCritic(), cfg, settings, seed=3)
    b = ActorCriticLearner(LSTMRLActorCritic(), cfg, settings, seed=3)
    before = [p.detach().clone() for p in a.network.parameters()]
    losses = a.update(ro)
    assert set(losses) >= {"loss_objective", "loss_critic", "loss_entropy", "entropy"}
    assert all(np.isfinite(v) for v in losses.values())
    assert any(not torch.equal(p, q) for p, q in zip(a.network.parameters(), before,
                                                      strict=True))
    b.load_state_dict(a.state_dict())
    a.update(ro)
    b.update(ro)
    for p, q in zip(a.network.parameters(), b.network.parameters(), strict=True):
        assert torch.equal(p, q)
    with pytest.raises(ValueError, match="seed"):
        ActorCriticLearner(LSTMRLActorCritic(), cfg, settings, seed=4).load_state_dict(
            a.state_dict())


def test_imitation_lowers_both_losses():
    torch.manual_seed(9)
    cfg = EnvConfig(scenario="cc", n_humans=2, **TRAIN_ENV)
    demos = run_demonstrations(cfg, list(range(4)), seed=0, slots=4)
    data = imitation_data(demos, cfg)
    assert data["action_valid"].sum() == data.shape[0] - 4
    learner = ActorCriticLearner(LSTMRLActorCritic(), cfg)
    start = learner.imitation_losses(data)
    history = learner.imitation(data, epochs=8, lr=0.01, batch_size=50)
    end = learner.imitation_losses(data)
    assert len(history) == 8
    assert end["loss_value"] < 0.5 * start["loss_value"]
    assert end["loss_policy"] < 0.75 * start["loss_policy"]
    empty = run_demonstrations(cfg.replace(n_humans=0), [0], seed=0, slots=1)
    with pytest.raises(ValueError, match="n_humans >= 1"):
        imitation_data(empty, cfg)


def test_actor_critic_raises_the_return_without_humans():
    """n_humans = 0 on a 2 m circular crossing: PPO learns to head for the goal."""
    torch.manual_seed(10)
    torch.set_num_threads(1)
    cfg = EnvConfig(scenario="cc", scenario_params={"circle_radius": 1.0}, n_humans=0,
                    time_limit=20.0, reward_mode="lookahead", robot_visible=False,
                    human_dt=0.25)
    learner = ActorCriticLearner(
        LSTMRLActorCritic(), cfg,
        ActorCriticSettings(episodes_per_batch=16, slots=16, lr=1e-3, minibatch_size=128))
    check = list(range(16))
    before = learner.collect(check, phase="val").summary()
    for k in range(8):
        learner.update(learner.collect(range(16 * k, 16 * k + 16)))
    after = learner.collect(check, phase="val").summary()
    greedy = learner.collect(check, phase="val", greedy=True).summary()
    assert after["return"] > before["return"] + 0.2
    assert greedy["success"] == 1.0 and greedy["return"] > 0.5
