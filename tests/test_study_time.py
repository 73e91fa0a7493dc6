"""The plan's predicted wall time: hand-computed from synthetic benchmark results."""

from __future__ import annotations

import json

import pytest

from socialzoo.experiments import study
from socialzoo.experiments.study_time import (
    JobCost,
    concurrency_speedups,
    describe,
    interpolate,
    load_rates,
    predict,
)

EVAL = {"rows": [{"policy": "sarl", "n_humans": 5, "episode_ms": 1000.0},
                 {"policy": "sarl", "n_humans": 15, "episode_ms": 3000.0},
                 {"policy": "sarl", "n_humans": 25, "episode_ms": 4000.0},
                 {"policy": "bp", "n_humans": 5, "episode_ms": 100.0}]}
TRAIN = {"results": {"sarl": {"extrapolated_full_run_min": {"process_lag1": 60.0,
                                                             "inline": 90.0}},
                     "lstm_rl": {"extrapolated_full_run_min": {"il_collect": 10.0,
                                                                "il_epochs": 5.0,
                                                                "rl": 45.0}}}}


def test_interpolation_is_linear_between_sizes_and_flat_beyond():
    points = [(5, 1.0), (15, 3.0), (25, 4.0)]
    assert [interpolate(points, n) for n in (3, 5, 10, 15, 20, 25, 40)] == \
        [1.0, 1.0, 2.0, 3.0, 3.5, 4.0, 4.0]
    with pytest.raises(ValueError, match="no measured points"):
        interpolate([], 5)


def test_prediction_by_hand():
    costs = [JobCost("test", "sarl", 10, 100, parallel=2),   # 100 x 2 s, two at once
             JobCost("test", "bp", 25, 10, parallel=2),      # 10 x 0.1 s (flat beyond 5)
             JobCost("train", "sarl", 5, 5000),              # half the reference run: 30 min
             JobCost("train", "lstm_rl", 5, 10000, parallel=2),  # 60 min, two at once
             JobCost("test", "cadrl", 5, 3), JobCost("train", "cadrl", 1, 0)]
    p = predict(costs, EVAL, TRAIN)
    assert p.test_s == pytest.approx(201.0) and p.train_s == pytest.approx(5400.0)
    # two at once, yet a job is never split: the longest job bounds each kind's wall time
    assert p.wall_s == pytest.approx(200.0 + 1800.0 + 3600.0)
    assert p.test_episodes == 113 and p.train_jobs == 2  # cadrl's finished run is not left
    assert p.unknown == ["test episodes of cadrl"]
    text = describe(p, ["a.json"])
    assert text.startswith("predicted wall time of what is left (less what has no measured "
                           "rate): 1.6 h with the study's jobs")
    assert "not counted (no measured rate): test episodes of cadrl" in text


CONCURRENCY = {"training": {"1x1": {"jobs": 1, "threads": 1, "rl_episodes_per_hour": 100.0},
                            "1x2": {"jobs": 1, "threads": 2, "rl_episodes_per_hour": 110.0},
                            "2x1": {"jobs": 2, "threads": 1, "rl_episodes_per_hour": 150.0}},
               "testing": {"1": {"jobs": 1, "test_episodes_per_hour": 10.0},
                           "2": {"jobs": 2, "test_episodes_per_hour": 20.0}}}


def test_measured_concurrency_replaces_the_linear_speedup():
    assert concurrency_speedups(CONCURRENCY) == {"train": {1: 1.0, 2: 1.5},
                                                 "test": {1: 1.0, 2: 2.0}}
    costs = [*[JobCost("train", "sarl", 5, 10000, parallel=2)] * 4,  # 60 min each, 1.5x
             *[JobCost("train", "sarl", 5, 10000, parallel=3)] * 6,  # three: not measured
             *[JobCost("test", "sarl", 5, 100, parallel=2)] * 3]     # 100 x 1 s, 2x for two
    p = predict(costs, EVAL, TRAIN, CONCURRENCY)
    assert p.train_s == pytest.approx(36000.0) and p.test_s == pytest.approx(300.0)
    assert p.wall_s == pytest.approx(4 * 3600.0 / 1.5 + 6 * 3600.0 / 3 + 300.0 / 2)
    assert predict(costs, EVAL, TRAIN).wall_s == pytest.approx(7200.0 + 7200.0 + 150.0)


def test_a_single_job_takes_its_own_time_whatever_the_jobs_at_once():
    one = [JobCost("train", "sarl", 5, 10000, parallel=2)]  # 60 min
    assert predict(one, EVAL, TRAIN, CONCURRENCY).wall_s == pytest.approx(3600.0)
    two = one * 2  # two at once at 1.5x: 80 min, not 2 x 60 and not 60
    assert predict(two, EVAL, TRAIN, CONCURRENCY).wall_s == pytest.approx(4800.0)
    bad = {"training": {"1x1": {"jobs": 1, "threads": 1, "rl_episodes_per_hour": 0.0}}}
    with pytest.raises(ValueError, match="no positive rl_episodes_per_hour"):
        concurrency_speedups(bad)


def test_missing_bad_and_empty_inputs(tmp_path):
    assert describe(predict([], EVAL, TRAIN), ["a"]) == "predicted wall time: nothing left to run"
    assert "no measured rates on this host" in describe(
        predict([JobCost("test", "sarl", 5, 1)], None, None), [])
    # rates were read, but none is for the jobs left: no "0 min" prediction
    nothing = describe(predict([JobCost("test", "orca", 5, 1)], EVAL, TRAIN), ["a"])
    assert nothing.startswith("predicted wall time: no measured rate on this host for any job "
                              "left (test episodes of orca); run `python benchmarks/eval_speed")
    assert load_rates(tmp_path / "none.json", tmp_path / "none2.json",
                      tmp_path / "none3.json") == (None, None, None, [])
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json is unreadable"):
        load_rates(bad, tmp_path / "none.json", tmp_path / "none3.json")
    with pytest.raises(ValueError, match="no positive episode_ms"):
        predict([], {"rows": [{"policy": "sarl", "n_humans": 5, "episode_ms": 0.0}]}, None)
    with pytest.raises(ValueError, match="kind must be 'train' or 'test'"):
        JobCost("sweep", "sarl", 5, 1)
    with pytest.raises(ValueError, match="parallel must be an integer >= 1"):
        JobCost("test", "sarl", 5, 1, parallel=0)


def test_plan_prints_the_prediction_from_the_given_rates(tmp_path, capsys):
    rates = tmp_path / "eval.json"
    rates.write_text(json.dumps(EVAL))
    args = ["plan", "study_test_noise", "scale=0.05", "study.results_dir=" + str(tmp_path / "r"),
            "--eval-rates", str(rates), "--train-rates", str(tmp_path / "none.json"),
            "--concurrency-rates", str(tmp_path / "none.json")]
    assert study.main(args) == 0
    out = capsys.readouterr().out
    # 30 settings of 5 trials at 15 humans, 3 s each, one per core (study.jobs)
    jobs = study.plan("study_test_noise", ["scale=0.05"])
    parallel = jobs[0].parallel
    assert f"{30 * 5 * 3.0 / parallel / 60:.0f} min with the study's jobs at once" in out
    assert "150 test episodes" in out


def test_lockstep_rows_of_eval_speed_are_not_the_plans_rates():
    from socialzoo.experiments.study_time import episode_rates

    with_lockstep = {"rows": [*EVAL["rows"],
                              {"policy": "sarl", "n_humans": 5, "episode_ms": 10.0,
                               "batch_size": 8}]}
    assert episode_rates(with_lockstep) == episode_rates(EVAL)
    assert episode_rates(with_lockstep)["sarl"][0] == (5, 1.0)
