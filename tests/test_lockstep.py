"""Trials in lockstep (socialzoo.lockstep, evaluate's batch_size) are the serial episodes:
the same rows, in the order of their seeds, for every robot policy."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from socialzoo.evaluation import EvalSetting, build, evaluate, run_episode
from socialzoo.lockstep import run_lockstep, supports_lockstep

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


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


@pytest.mark.parametrize(("policy", "checkpoint", "env"), CASES,
                         ids=[f"{p}-{e['scenario']}" for p, _, e in CASES])
def test_lockstep_rows_are_the_serial_rows(policy, checkpoint, env):
    setting = EvalSetting(policy=policy, checkpoint=checkpoint, trials=5,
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
