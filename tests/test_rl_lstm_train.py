"""LSTM-RL through the training stack: the actor-critic run (resume equivalence,
checkpoint -> policy) and the value-based variant on the look-ahead trainer."""

import csv

import numpy as np
import pytest
import torch

from socialzoo.envs import EnvConfig, SocialNavCore
from socialzoo.networks.checkpoint import load_checkpoint
from socialzoo.policies import make_policy
from socialzoo.rl.ac_trainer import ActorCriticTrainer
from socialzoo.rl.actor_critic import ActorCriticSettings
from socialzoo.rl.trainer import ILSettings, RLSettings, Trainer, TrainSettings


def _env():
    return EnvConfig(scenario="cc", scenario_params={"circle_radius": 3.0}, human_model="sfm",
                     n_humans=2, robot_visible=False, reward_mode="lookahead",
                     action_type="discrete", human_dt=0.0125, time_limit=12.0)


def _ac_settings(episodes):
    return TrainSettings(policy="lstm_rl", env=_env(), seed=5,
                         il=ILSettings(episodes=3, epochs=1, slots=3),
                         train=RLSettings(episodes=episodes, val_interval=4, val_episodes=2,
                                          checkpoint_interval=4),
                         ac=ActorCriticSettings(episodes_per_batch=4, slots=4, epochs=2,
                                                minibatch_size=32),
                         final_eval_episodes=2)


def _rows(path):
    with open(path, newline="") as handle:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(handle)]


@pytest.mark.slow
def test_actor_critic_run_resumes_to_the_same_curve(tmp_path):
    straight, split = tmp_path / "straight", tmp_path / "split"
    ActorCriticTrainer(_ac_settings(12), straight, config={"run": 1}, progress=False,
                       tensorboard=False).run()
    ActorCriticTrainer(_ac_settings(4), split, config={"run": 1}, progress=False,
                       tensorboard=False).run()
    ActorCriticTrainer(_ac_settings(12), split, config={"run": 1}, progress=False,
                       tensorboard=False).run(resume=True)
    curve = _rows(straight / "episodes.csv")
    assert [int(r["episode"]) for r in curve] == list(range(12))
    assert curve == _rows(split / "episodes.csv")
    assert [int(r["episode"]) for r in _rows(straight / "validation.csv")] == [0, 4, 8]
    assert _rows(straight / "validation.csv") == _rows(split / "validation.csv")
    a = load_checkpoint(straight / "checkpoints/last.pt")
    b = load_checkpoint(split / "checkpoints/last.pt")
    assert a["policy"] == "lstm_rl" and a["episode"] == 12
    for key in a["weights"]:
        assert torch.equal(a["weights"][key], b["weights"][key]), key
    assert all(r["loss"] != "" for r in curve)  # the PPO updates ran
    for name in ("il.csv", "il_summary.json", "summary.json", "checkpoints/best.pt",
                 "checkpoints/il.pt"):
        assert (straight / name).exists(), name
    # the best checkpoint is a robot policy at any crowd size (greedy, continuous actions)
    policy = make_policy("lstm_rl", checkpoint=str(straight / "checkpoints/best.pt"))
    config = EnvConfig(scenario="cc", human_model="sfm", n_humans=6)
    core = SocialNavCore(config, batch_size=1)
    core.reset(0, seed=1)
    policy.reset(config)
    robot, humans = core.robot_observation()
    action = policy.act({"robot": robot[0], "humans": humans[0]})
    assert action.shape == (2,) and np.linalg.norm(action) <= config.robot_v_max + 1e-9


def test_actor_critic_settings_are_checked():
    settings = _ac_settings(2)
    settings.ac.clip_epsilon = 1.5
    with pytest.raises(ValueError, match="clip_epsilon"):
        settings.validate()


def test_lstm_rl_value_trains_on_the_lookahead_stack(tmp_path):
    settings = TrainSettings(policy="lstm_rl_value", env=_env(), seed=2,
                             il=ILSettings(episodes=3, epochs=1, slots=3),
                             train=RLSettings(episodes=2, batches_per_episode=3, batch_size=16,
                                              val_interval=2, val_episodes=1,
                                              collector="inline", policy_lag=0),
                             final_eval_episodes=0)
    Trainer(settings, tmp_path, progress=False, tensorboard=False).run()
    last = load_checkpoint(tmp_path / "checkpoints/last.pt")
    assert last["network"]["kind"] == "lstm_rl_value" and last["episode"] == 2
    assert all(r["loss"] != "" for r in _rows(tmp_path / "episodes.csv"))
    policy = make_policy("lstm_rl_value", checkpoint=str(tmp_path / "checkpoints/best.pt"))
    config = EnvConfig(scenario="cc", human_model="sfm", n_humans=4, action_type="discrete")
    policy.reset(config)
    core = SocialNavCore(config, batch_size=1)
    core.reset(0, seed=0)
    robot, humans = core.robot_observation()
    assert 0 <= int(policy.act({"robot": robot[0], "humans": humans[0]})) < 81
