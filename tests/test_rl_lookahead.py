"""One-step look-ahead: rewards equal the env's, the best action is picked, ε, prediction."""

import copy

import numpy as np
import pytest
import torch
from torch import nn

from socialzoo.envs import EnvConfig, SocialNavCore
from socialzoo.policies.lookahead import HumanPredictor, LookaheadPlanner
from socialzoo.rl.episodes import episode_seed, run_episode
from socialzoo.rl.lookahead import LookaheadActor, epsilon_greedy
from socialzoo.rl.trainer import epsilon_at


class GoalDistanceValue(nn.Module):
    """V(s) = -0.1 * distance to the goal: prefers states closer to the goal."""

    def forward(self, states):
        return -0.1 * states[..., 0, :1]


def _core(n_humans=1, human_model="sfm", seed=4, **options):
    cfg = EnvConfig(scenario="cc", human_model=human_model, n_humans=n_humans,
                    robot_visible=False, reward_mode="lookahead", action_type="discrete",
                    **options)
    core = SocialNavCore(cfg, batch_size=1)
    core.reset(0, seed=seed)
    return cfg, core


def _place(core, robot, goal, humans, velocities):
    core.robot.position[0] = robot
    core.robot_goal[0] = goal
    core.state.position[0] = humans
    core.state.velocity[0] = velocities


def test_rewards_equal_the_env_reward_for_every_action():
    cfg, core = _core(n_humans=2)
    _place(core, (0.0, 0.0), (0.0, 0.4), [(0.75, 0.0), (0.0, -0.9)], [(-0.5, 0.0), (0.0, 0.3)])
    planner = LookaheadPlanner(GoalDistanceValue(), cfg)
    robot, humans = core.robot_observation()
    rewards = planner.rewards(robot, humans)[0]
    expected = []
    for a in range(planner.n_actions):
        trial = copy.deepcopy(core)
        expected.append(trial.step(np.array([a])).reward[0])
    assert np.allclose(rewards, expected, atol=1e-12)
    assert rewards.min() == cfg.collision_penalty and rewards.max() == cfg.success_reward


@pytest.mark.parametrize("n_humans", [0, 1, 5])
def test_compiled_rewards_equal_the_reference_exactly(n_humans):
    rng = np.random.default_rng(n_humans)
    cfg = EnvConfig(scenario="cc", human_model="sfm", n_humans=n_humans, robot_visible=False,
                    reward_mode="lookahead", action_type="discrete")
    planner = LookaheadPlanner(GoalDistanceValue(), cfg)
    robot = np.zeros((6, 9))
    robot[:, 0:2] = rng.uniform(-1, 1, (6, 2))
    robot[:, 4:6] = robot[:, 0:2] + rng.uniform(-0.5, 0.5, (6, 2))  # goals nearby
    robot[:, 6], robot[:, 7] = 0.3, 1.0
    humans = np.zeros((6, n_humans, 7))
    humans[..., 0:2] = rng.uniform(-1.5, 1.5, (6, n_humans, 2))
    humans[..., 2:4] = rng.uniform(-1, 1, (6, n_humans, 2))
    humans[..., 4] = rng.uniform(0.2, 0.4, (6, n_humans))
    fast, ref = planner.rewards(robot, humans), planner.rewards_reference(robot, humans)
    assert np.array_equal(fast, ref)
    assert len(np.unique(ref)) > (3 if n_humans == 5 else 1)  # several reward cases occur


def test_lookahead_picks_the_best_action_by_hand():
    cfg, core = _core()
    # no human nearby: all rewards 0, the best action is the fastest one toward the goal
    _place(core, (0.0, 0.0), (5.0, 0.0), [(0.0, 20.0)], [(0.0, 0.0)])
    planner = LookaheadPlanner(GoalDistanceValue(), cfg)
    predictor = HumanPredictor(cfg, "constant_velocity")
    robot, humans = core.robot_observation()
    result = planner.evaluate(robot, humans, *predictor.from_core(core))
    assert result.actions[0] == 1 + 5 * 0 + 4  # heading 0 (toward the goal), top speed
    assert np.allclose(planner.action_set[result.actions[0]], (1.0, 0.0))
    # a human standing on the straight path: that action would collide (-0.25); the pick
    # is the best of R + γ̄ V, computed here by hand for every action
    _place(core, (0.0, 0.0), (5.0, 0.0), [(0.7, 0.0)], [(0.0, 0.0)])
    robot, humans = core.robot_observation()
    result = planner.evaluate(robot, humans, *predictor.from_core(core))
    by_hand = []
    for u in planner.action_set:
        end = np.array([0.0, 0.0]) + u * cfg.robot_step
        # closest approach of the segment 0 -> end to the human at (0.7, 0)
        s = np.clip(np.dot([0.7, 0.0], end) / max(np.dot(end, end), 1e-12), 0, 1)
        d = np.linalg.norm(s * end - np.array([0.7, 0.0])) - 0.6
        r = -0.25 if d < 0 else ((d - 0.2) * 0.5 * 0.25 if d < 0.2 else 0.0)
        by_hand.append(r + cfg.discount * -0.1 * np.linalg.norm(np.array([5.0, 0.0]) - end))
    assert np.allclose(result.values[0], by_hand, atol=1e-6)
    assert result.actions[0] == int(np.argmax(by_hand))
    assert result.rewards[0, 5] == -0.25 and result.actions[0] != 5


def test_model_prediction_is_the_next_env_state():
    for model in ("sfm", "hsfm"):
        cfg, core = _core(n_humans=3, human_model=model, seed=11)
        for _ in range(3):
            core.step(np.array([3]))
        predicted = HumanPredictor(cfg, "model").from_core(core)
        core.step(np.array([40]))  # any action: the robot is invisible to the humans
        assert np.allclose(predicted[0], core.state.position, atol=1e-12)
        assert np.allclose(predicted[1], core.state.velocity, atol=1e-12)


def test_epsilon_schedule():
    assert epsilon_at(0) == 0.5
    assert epsilon_at(2000) == pytest.approx(0.3)
    assert epsilon_at(3999) == pytest.approx(0.1 + 0.4 / 4000)
    assert epsilon_at(4000) == 0.1 and epsilon_at(9999) == 0.1
    assert epsilon_at(10, start=1.0, end=0.0, decay=20) == pytest.approx(0.5)
    rng = np.random.default_rng(0)
    picks = [epsilon_greedy(7, 0.25, 81, rng) for _ in range(4000)]
    explored = np.mean([p != 7 for p in picks])
    assert 0.25 * 80 / 81 - 0.03 < explored < 0.25 * 80 / 81 + 0.03
    assert all(epsilon_greedy(7, 0.0, 81, rng) == 7 for _ in range(50))


def test_episode_reproducible_from_its_seed():
    cfg, core = _core(n_humans=2, time_limit=8.0)
    torch.manual_seed(0)
    from socialzoo.networks.sarl import SARLValueNet

    net = SARLValueNet()
    actor = LookaheadActor(LookaheadPlanner(net, cfg), HumanPredictor(cfg, "model"), core=core)
    seed = episode_seed(0, "train", 5)
    runs = [run_episode(core, actor, 5, seed, 0.4, np.random.default_rng([0, 5]))
            for _ in range(2)]
    assert runs[0].steps == runs[1].steps > 0
    assert torch.equal(runs[0].states, runs[1].states)
    assert np.array_equal(runs[0].rewards, runs[1].rewards)
    assert runs[0].states.shape == (runs[0].steps, 2, 13)
    assert episode_seed(0, "train", 5) != episode_seed(0, "val", 5)


def test_model_predictor_follows_a_mixed_crowd():
    cfg = EnvConfig(scenario="cc", human_model=["orca", "sfm", "hsfm"], n_humans=3,
                    robot_visible=False, reward_mode="lookahead", action_type="discrete")
    core = SocialNavCore(cfg, batch_size=1)
    core.reset(0, seed=4)
    position, velocity = HumanPredictor(cfg, "model").from_core(core)
    before = core.state.position.copy()
    core.step(np.array([0]))  # the robot is invisible: the crowd moves as predicted
    assert np.allclose(position, core.state.position, atol=1e-12)
    assert np.allclose(velocity, core.state.velocity, atol=1e-12)
    assert not np.allclose(position, before)


def test_crowd_model_demonstrator_refuses_a_mixed_crowd():
    from socialzoo.rl.episodes import ModelDemonstrator

    cfg = EnvConfig(scenario="cc", human_model=["orca", "sfm"], n_humans=2)
    with pytest.raises(ValueError, match="il.demonstrator=orca"):
        ModelDemonstrator(cfg)
