"""Trials in lockstep (socialzoo.lockstep, evaluate's batch_size) are the serial episodes:
the same rows, in the order of their seeds, for every robot policy."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from socialzoo.experiments.evaluation import EvalSetting, build, evaluate, run_episode
from socialzoo.experiments.lockstep import run_lockstep, supports_lockstep

ROOT = Path(__file__).resolve().parents[1]
SARL = str(ROOT / "checkpoints/sarl_hs_hsfm_n5_s0/best.pt")
CASES = [
    ("bp", None, {"scenario": "cc", "human_model": "hsfm", "n_humans": 5}),
    ("ssp", None, {"scenario": "ccso", "human_model": "sfm", "n_humans": 4, "noise": 0.1}),
    ("orca", None, {"scenario": "hs", "human_model": "orca", "n_humans": 6}),
    ("sarl", SARL, {"scenario": "pt", "human_model": "hsfm", "n_humans": 5, "noise": 0.2}),
    ("sarl", SARL, {"scenario": "ccso", "human_model": "hsfm", "n_humans": 3}),
    ("lstm_rl_value", str(ROOT / "checkpoints/lstm_rl_value_hs_hsfm_n5_s0/best.pt"),
     {"scenario": "cc", "human_model": "orca", "n_humans": 4}),
    ("lstm_rl", str(ROOT / "checkpoints/lstm_rl_hs_hsfm_n5_s0/best.pt"),
     {"scenario": "cc", "human_model": "sfm", "n_humans": 4}),
    ("cadrl", str(ROOT / "checkpoints/study_scale0.05/cadrl_hs_hsfm_n1_s0/best.pt"),
     {"scenario": "rc", "human_model": "hsfm", "n_humans": 3}),
]
#: The study's protocol: the value policies' look-ahead queries the crowd's model.
MODEL_CASES = [
    ("sarl", SARL, {"scenario": "pt", "human_model": "sfm", "n_humans": 6}),
    ("cadrl", str(ROOT / "checkpoints/study_scale0.05/cadrl_hs_hsfm_n1_s0/best.pt"),
     {"scenario": "cc", "human_model": "orca", "n_humans": 5}),
]


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


@pytest.mark.parametrize(("policy", "checkpoint", "env", "params"),
                         [(*case, {}) for case in CASES]
                         + [(*case, {"predictor": "model"}) for case in MODEL_CASES],
                         ids=[f"{p}-{e['scenario']}" for p, _, e in CASES]
                         + [f"{p}-{e['scenario']}-model" for p, _, e in MODEL_CASES])
def test_lockstep_rows_are_the_serial_rows(policy, checkpoint, env, params):
    setting = EvalSetting(policy=policy, checkpoint=checkpoint, trials=5, policy_params=params,
                          env={**env, "time_limit": 20.0})
    serial_env, serial_policy = build(setting)
    seeds = [1000 + k for k in range(5)]
    serial = [run_episode(serial_env, serial_policy, s)[0] for s in seeds]
    _, policy_object = build(setting)
    lockstep = run_lockstep(serial_env.config, policy_object, seeds, batch_size=2)
    assert len(lockstep) == 5
    assert [_same(a, b) for a, b in zip(serial, lockstep, strict=True)] == [True] * 5
    assert {r["outcome"] for r in serial} <= {"success", "collision", "timeout"}


def test_a_different_episode_is_told_apart():
    setting = EvalSetting(policy="bp", env={"scenario": "cc", "n_humans": 5}, trials=2)
    env, policy = build(setting)
    rows = run_lockstep(env.config, policy, [1000, 1001], batch_size=2)
    assert not _same(rows[0], rows[1])  # the comparison can say no
    assert _same(rows[0], run_lockstep(env.config, policy, [1000], batch_size=4)[0])


def test_settings_lockstep_cannot_play_are_refused():
    env, policy = build(EvalSetting(policy="bp", env={"n_humans": 2}, trials=1))
    assert supports_lockstep(env.config, policy) == ""
    with pytest.raises(ValueError, match="batch_size must be an integer >= 1, got 0"):
        run_lockstep(env.config, policy, [1000], batch_size=0)
    goal_env, _ = build(EvalSetting(policy="bp", trials=1,
                                    env={"n_humans": 2, "observation_frame": "goal"}))
    assert "observation_frame='goal'" in supports_lockstep(goal_env.config, policy)
    with pytest.raises(ValueError, match="cannot run trials in lockstep: observation_frame"):
        run_lockstep(goal_env.config, policy, [1000], batch_size=2)
    assert run_lockstep(env.config, policy, [], batch_size=1) == []
    policy.episode_state = True
    assert "keeps state" in supports_lockstep(env.config, policy)


def test_evaluate_with_batch_size_writes_the_serial_csv_and_resumes(tmp_path):
    setting = EvalSetting(policy="ssp", trials=7, env={"scenario": "pt", "n_humans": 5,
                                                        "noise": 0.1})
    evaluate(setting, tmp_path / "serial", progress=False)
    partial = EvalSetting(policy="ssp", trials=3, env=dict(setting.env))
    evaluate(partial, tmp_path / "lockstep", progress=False, batch_size=4)
    evaluate(setting, tmp_path / "lockstep", progress=False, batch_size=4, save_episodes=2)
    serial = (tmp_path / "serial" / "episodes.csv").read_bytes()
    assert (tmp_path / "lockstep" / "episodes.csv").read_bytes() == serial
    with pytest.raises(ValueError, match="batch_size must be an integer >= 1, got 1.5"):
        evaluate(setting, tmp_path / "other", progress=False, batch_size=1.5)


def test_the_model_predictor_reads_the_slots_it_is_given():
    """predictor="model" queries the batched core: with a slot idle, the active slots'
    observations come with their own slots (not the first ones)."""
    setting = EvalSetting(policy="sarl", checkpoint=SARL, trials=3,
                          policy_params={"predictor": "model"},
                          env={"scenario": "cc", "human_model": "sfm", "n_humans": 4,
                               "time_limit": 15.0})
    env, serial_policy = build(setting)
    seeds = [1000, 1001, 1002]
    serial = [run_episode(env, serial_policy, s)[0] for s in seeds]
    _, policy = build(setting)
    lockstep = run_lockstep(env.config, policy, seeds, batch_size=2)  # a slot idles at the end
    assert [_same(a, b) for a, b in zip(serial, lockstep, strict=True)] == [True] * 3


def test_act_batch_in_groups_chooses_what_one_pass_chooses():
    import numpy as np

    from socialzoo.envs.core import SocialNavCore

    setting = EvalSetting(policy="sarl", checkpoint=SARL, trials=1,
                          env={"scenario": "cc", "human_model": "hsfm", "n_humans": 6})
    env, policy = build(setting)
    policy.reset(env.config)
    core = SocialNavCore(env.config, batch_size=5)
    for b in range(5):
        core.reset(b, seed=1000 + b)
    robot, humans = core.robot_observation()
    policy.batch_rows = None
    whole = policy.act_batch(robot, humans)
    policy.batch_rows = 81 * 6 * 2  # groups of two observations, then one
    np.testing.assert_array_equal(policy.act_batch(robot, humans), whole)
    policy.batch_rows = 1  # one observation per pass
    np.testing.assert_array_equal(policy.act_batch(robot, humans), whole)
    assert len({tuple(a) for a in whole}) > 1  # five different states, not one action
