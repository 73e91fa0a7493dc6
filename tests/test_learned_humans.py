"""Learned humans: the humans-only env mode, MAPPO for the human group, learned crowds in
the env (mixed crowds included), crowd metrics and the fail-fast checks."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch
from pettingzoo.test import parallel_api_test

import socialzoo
from socialzoo.envs import split_human_observation
from socialzoo.envs.config import HUMAN_REWARD_LEARNED, EnvConfig
from socialzoo.envs.torchrl_humans import HumanGroupEnv
from socialzoo.metrics import EpisodeRecord
from socialzoo.metrics.crowd import crowd_disturbance, crowd_metrics
from socialzoo.networks.checkpoint import save_checkpoint
from socialzoo.rl.human_trainer import HumanTrainer, HumanTrainSettings
from socialzoo.rl.mappo import advantages, build_actor, build_critic, build_loss

TINY = {"scenario": "cc", "scenario_params": {"circle_radius": 3.0}, "human_model": "sfm",
        "robot": False, "time_limit": 12.0, "human_reward": HUMAN_REWARD_LEARNED}


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A learned crowd trained briefly on a trivial CC (2 humans, r = 3 m, no robot)."""
    run = tmp_path_factory.mktemp("learned_humans")
    settings = HumanTrainSettings(env=EnvConfig(n_humans=2, **TINY), n_envs=8,
                                  steps_per_batch=32, iterations=12, hidden=(64, 64),
                                  lr=1e-3, minibatch_size=128, eval_episodes=4, seed=3)
    trainer = HumanTrainer(settings, run)
    summary = trainer.run()
    return run, trainer, summary


# -- the humans-only mode ------------------------------------------------------------------


def test_parallel_api_in_humans_only_mode():
    parallel_api_test(socialzoo.parallel_env(n_humans=3, robot=False, human_model="sfm",
                                             time_limit=5.0), num_cycles=30)


def test_humans_only_episode_ends_when_every_human_reached_its_first_goal():
    env = socialzoo.parallel_env(n_humans=3, robot=False, human_model="sfm",
                                 scenario_params={"circle_radius": 3.0}, time_limit=20.0,
                                 human_reward=HUMAN_REWARD_LEARNED)
    assert env.possible_agents == ["human_0", "human_1", "human_2"]
    assert env.config.robot_visible is False
    obs, _ = env.reset(seed=1)
    assert set(obs) == set(env.possible_agents)
    # the robot is not seen
    np.testing.assert_array_equal(split_human_observation(obs["human_0"])["robot"], 0.0)
    with pytest.raises(ValueError, match="robot"):
        env.step({"robot": np.zeros(2)})
    returns = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step({})  # the scripted crowd
        for h, r in rewards.items():
            returns[h] += r
    assert all(terms.values()) and not any(truncs.values())
    for h in env.possible_agents:
        assert infos[h]["arrived"] and infos[h]["success"] and not infos[h]["collided"]
        assert 4.0 < infos[h]["time_to_goal"] < 10.0
        assert returns[h] > 5.0  # ~6 m of progress + 1 on arrival, minus small penalties
    crowd = infos["human_0"]["crowd"]
    assert crowd["human_success"] == 1.0 and crowd["human_collisions"] == 0.0
    assert crowd["human_robot_min_distance"] is None  # undefined without a robot


def test_humans_only_mode_truncates_at_the_time_limit():
    env = socialzoo.parallel_env(n_humans=2, robot=False, human_model="sfm", time_limit=2.0)
    env.reset(seed=0)
    steps = 0
    while env.agents:
        _, _, terms, truncs, infos = env.step({h: np.zeros(2) for h in env.agents})
        steps += 1
    assert steps == 8 and all(truncs.values()) and not any(terms.values())
    assert not infos["human_0"]["arrived"] and infos["human_0"]["time_to_goal"] is None


def test_default_human_reward_is_unchanged_with_the_robot():
    """robot=True and default weights: an external human's reward is still its progress."""
    env = socialzoo.parallel_env(n_humans=2, human_model="sfm", robot_visible=False,
                                 obs_dtype="float64")
    obs, _ = env.reset(seed=6)
    own = split_human_observation(obs["human_1"])["self"]
    before = np.linalg.norm(own[4:6] - own[:2])
    obs, rewards, *_ = env.step({"robot": np.zeros(2), "human_1": np.array([0.0, 1.0])})
    own = split_human_observation(obs["human_1"])["self"]
    after = np.linalg.norm(own[4:6] - own[:2])
    assert rewards["human_1"] == pytest.approx(before - after, abs=1e-12)
    assert rewards["human_0"] == 0.0


def test_human_reward_terms():
    """Effort and discomfort weights act; a human told to stand still earns ~0 progress."""
    cfg = dict(n_humans=2, robot=False, human_model="sfm", obs_dtype="float64")
    plain = socialzoo.parallel_env(**cfg)
    effort = socialzoo.parallel_env(**cfg, human_reward={"effort": -1.0})
    rewards = []
    for env in (plain, effort):
        env.reset(seed=2)
        _, r, *_ = env.step({"human_0": np.array([1.0, 0.0]), "human_1": np.zeros(2)})
        rewards.append(r)
    v = effort.core.state.velocity[0, 0]
    assert rewards[1]["human_0"] == pytest.approx(rewards[0]["human_0"] - np.linalg.norm(v),
                                                  abs=1e-9)


# -- multi-agent PPO -----------------------------------------------------------------------


@pytest.mark.parametrize("critic", ["mappo", "ippo"])
def test_multi_agent_loss_runs_on_a_tiny_config(critic):
    env = HumanGroupEnv(EnvConfig(n_humans=3, **TINY), batch_size=2, n_neighbors=2)
    actor = build_actor(3, 2, (16,))
    value = build_critic(3, 2, (16,), critic)
    loss = build_loss(actor, value)
    with torch.no_grad():
        batch = env.rollout(10, actor, break_when_any_done=False)
    assert batch.get(("human", "action")).shape == (2, 10, 3, 2)
    advantages(loss, batch)
    out = loss(batch)
    total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
    total.backward()
    grads = [p.grad for p in loss.parameters() if p.grad is not None]
    assert grads and all(torch.isfinite(g).all() for g in grads)


def test_human_return_goes_up_on_a_trivial_scenario(trained):
    _, trainer, summary = trained
    first = trainer.history[0]["reward_per_step"]
    last = np.mean([row["reward_per_step"] for row in trainer.history[-3:]])
    assert last > first + 0.03, (first, last)
    assert summary["final_evaluation"]["episodes"] == 4


def test_resume_continues_from_last_checkpoint(trained, tmp_path):
    run, trainer, _ = trained
    settings = HumanTrainSettings(**{**trainer.s.__dict__, "iterations": 13, "eval_episodes": 0})
    shutil.copytree(run / "checkpoints", tmp_path / "checkpoints")
    # a run killed after iteration 12's checkpoint had logged two more iterations
    lines = (run / "iterations.csv").read_text().splitlines()
    (tmp_path / "iterations.csv").write_text("\n".join(lines + lines[-2:]) + "\n")
    segment = torch.load(run / "checkpoints" / "last.pt", weights_only=False)
    resumed = HumanTrainer(settings, tmp_path)
    summary = resumed.run(resume=True)
    assert summary["iterations"] == 13 and len(resumed.history) == 13
    logged = [int(line.split(",")[0]) for line in
              (tmp_path / "iterations.csv").read_text().splitlines()[1:]]
    assert logged == list(range(1, 14))  # the rows after the checkpoint are redone, once
    assert summary["wall_time_s"] > segment["training"]["wall_time_s"] > 0.0


# -- learned crowds in the env -------------------------------------------------------------


def _positions(env, steps, actions=None):
    env.reset(seed=11)
    out = []
    for _ in range(steps):
        env.step({"robot": np.zeros(2), **(actions(env) if actions else {})})
        out.append(env.core.state.position[0].copy())
    return np.array(out)


def test_learned_checkpoint_changes_human_behaviour(trained):
    run, _, _ = trained
    path = str(run / "checkpoints" / "best.pt")
    base = dict(n_humans=3, human_model="sfm", scenario_params={"circle_radius": 3.0})
    scripted = _positions(socialzoo.parallel_env(**base), 12)
    learned_env = socialzoo.parallel_env(**base, human_policy="learned", human_checkpoint=path)
    learned = _positions(learned_env, 12)  # trained with 2 humans, runs with 3
    assert np.abs(learned - scripted).max() > 0.05
    start = scripted[0]  # and the learned humans still walk somewhere (not frozen)
    assert np.linalg.norm(learned[-1] - start, axis=-1).min() > 0.5


def test_mixed_crowd_keeps_scripted_humans_exactly_scripted(trained):
    run, _, _ = trained
    path = str(run / "checkpoints" / "best.pt")
    base = dict(n_humans=3, human_model="sfm", scenario_params={"circle_radius": 3.0})
    mixed = socialzoo.parallel_env(**base, human_policy="learned", human_checkpoint=path,
                                   learned_humans=["human_0"])
    mixed_pos = _positions(mixed, 12)
    assert not mixed.core._learned_given[0, 1:].any()  # human_1, human_2: scripted drive
    crowd = mixed.core.learned

    def learned_action(env):  # the learned intent of human_0, passed from outside
        own, seen, others = env.core.human_observation(dtype=np.float32)
        return {"human_0": crowd.intent(own, seen, others)[0, 0]}

    replay = _positions(socialzoo.parallel_env(**base), 12, learned_action)
    np.testing.assert_array_equal(mixed_pos, replay)  # the very same crowd, bit for bit
    scripted = _positions(socialzoo.parallel_env(**base), 12)
    assert np.abs(mixed_pos[:, 0] - scripted[:, 0]).max() > 0.05  # human_0 is learned


# -- fail fast -----------------------------------------------------------------------------


def test_bad_config_fails_fast(trained, tmp_path):
    run, _, _ = trained
    path = run / "checkpoints" / "best.pt"
    with pytest.raises(ValueError, match="human_checkpoint"):
        EnvConfig(human_policy="learned")
    with pytest.raises(ValueError, match="human_policy"):
        EnvConfig(human_policy="clever")
    with pytest.raises(ValueError, match=r"learned_humans \['human_7'\]"):
        EnvConfig(n_humans=3, human_policy="learned", human_checkpoint=str(path),
                  learned_humans=["human_7"])
    with pytest.raises(ValueError, match="human_policy='learned'"):
        EnvConfig(learned_humans=["human_0"])
    with pytest.raises(ValueError, match="unknown human_reward weight"):
        EnvConfig(human_reward={"speed": 1.0})
    with pytest.raises(ValueError, match="n_humans >= 1"):
        EnvConfig(robot=False, n_humans=0)
    with pytest.raises(FileNotFoundError, match="none.pt"):
        socialzoo.parallel_env(human_policy="learned", human_checkpoint=str(tmp_path / "none.pt"))
    other = tmp_path / "sarl.pt"  # a robot policy's checkpoint
    save_checkpoint(other, {"policy": "sarl", "network": {"kind": "sarl", "dims": {}},
                            "weights": {}})
    with pytest.raises(ValueError, match="not a learned crowd"):
        socialzoo.parallel_env(human_policy="learned", human_checkpoint=str(other))
    data = torch.load(path, weights_only=True)
    data["human_observation_layout"] = {**data["human_observation_layout"],
                                        "features": "world_frame_v0"}
    wrong = tmp_path / "layout.pt"
    torch.save(data, wrong)
    with pytest.raises(ValueError, match="observation layout"):
        socialzoo.parallel_env(human_policy="learned", human_checkpoint=str(wrong))
    with pytest.raises(ValueError, match="robot_policy"):
        HumanGroupEnv(EnvConfig(n_humans=2), batch_size=2)
    with pytest.raises(ValueError, match="mappo.critic"):
        HumanTrainSettings(env=EnvConfig(n_humans=2, robot=False), critic="coma").validate()


# -- crowd metrics -------------------------------------------------------------------------


def _record(human_position, goal, robot_position=None):
    t1, n = human_position.shape[:2]
    robot = np.tile([50.0, 50.0], (t1, 1)) if robot_position is None else robot_position
    return EpisodeRecord(dt=0.25, robot_position=robot, robot_velocity=np.zeros((t1, 2)),
                         human_position=human_position, human_radius=np.full(n, 0.3),
                         robot_radius=0.3, robot_start=robot[0], robot_goal=robot[0],
                         rewards=np.zeros(t1 - 1), min_step_distance=np.full(t1 - 1, 9.0),
                         outcome="timeout", human_goal=goal)


def test_crowd_metrics_by_hand():
    t = np.arange(9)[:, None]
    a = np.concatenate([0.5 * t, np.zeros_like(t)], axis=1)  # 0 -> 4 m along x
    b = np.concatenate([np.zeros_like(t), 10.0 + 0.5 * t], axis=1)  # far away, along y
    pos = np.stack([a, b], axis=1).astype(float)
    goal = np.array([[4.0, 0.0], [0.0, 100.0]])
    m = crowd_metrics(_record(pos, goal), robot=False)
    assert m["human_success"] == 0.5 and m["human_arrival"] == 0.5
    # human 0 is within 0.3 m of its goal first at sample 8 (x = 4.0; 3.5 at sample 7)
    assert m["human_time_to_goal"] == pytest.approx(8 * 0.25)
    assert m["human_collisions"] == 0.0 and m["path_irregularity"] == 0.0
    k = np.arange(1, 9)
    closest = np.hypot(0.5 * k, 10.0 + 0.5 * k).min() - 0.6
    assert m["human_min_distance"] == pytest.approx(closest)
    zig = pos.copy()
    zig[1::2, 0, 1] = 0.2  # human 0 zig-zags
    irregular = crowd_metrics(_record(zig, goal), robot=False)["path_irregularity"]
    assert irregular > 0.1
    crash = pos.copy()
    crash[:, 1] = a + np.array([0.4, 0.0])  # human 1 overlaps human 0 from sample 2 on
    crash[:2, 1] = [5.0, 5.0]
    hit = crowd_metrics(_record(crash, np.array([[4.0, 0.0], [4.4, 0.0]])), robot=False)
    assert hit["human_success"] == 0.0 and hit["human_collisions"] == 1.0
    assert hit["humans_collided"] == 1.0
    with_robot = crowd_metrics(_record(pos, goal, robot_position=a + np.array([0.0, 0.5])))
    assert with_robot["human_success"] == 0.0 and with_robot["human_robot_min_distance"] < 0
    delta = crowd_disturbance([with_robot], [m])
    assert delta["human_success_delta"] == -0.5


# -- a trained (look-ahead) robot among learned humans ----------------------------------------


@pytest.mark.parametrize("predictor", ["constant_velocity", "model"])
def test_lookahead_robot_drives_all_slots_in_one_pass(predictor):
    from socialzoo.networks.sarl import SARLValueNet
    from socialzoo.policies.learned import SARLPolicy

    torch.manual_seed(0)
    config = EnvConfig(n_humans=3, **{**TINY, "robot": True})
    policy = SARLPolicy(network=SARLValueNet(), predictor=predictor)
    policy.reset(config)
    env = HumanGroupEnv(config, batch_size=3, seed=5, robot_policy=policy)
    env.reset()
    robot, humans = env.core.robot_observation(dtype=np.float32)
    batched = policy.act_batch(robot, humans, core=env.core)
    # slot by slot: the same planner on each slot's own observation and prediction
    nxt = (policy.predictor.from_core(env.core) if predictor == "model"
           else policy.predictor.from_observation(humans.astype(np.float64)))
    for b in range(3):
        one = policy.planner.evaluate(robot[b:b + 1].astype(np.float64),
                                      humans[b:b + 1].astype(np.float64),
                                      nxt[0][b:b + 1], nxt[1][b:b + 1])
        np.testing.assert_array_equal(batched[b], policy.planner.action_set[one.actions[0]])
    assert batched.shape == (3, 2)
    assert (np.linalg.norm(batched, axis=1) <= config.robot_v_max + 1e-9).all()
    start = env.core.robot.position.copy()
    rollout = env.rollout(4, break_when_any_done=False)
    assert rollout[("next", "human", "reward")].shape == (3, 4, 3, 1)
    assert not np.allclose(env.core.robot.position, start)  # the robot moved in every run
    if predictor == "model":
        with pytest.raises(ValueError, match="3 slots, got 2"):
            policy.act_batch(robot[:2], humans[:2], core=env.core)
