"""evaluate.py and socialzoo.evaluation: protocol, resume, errors; plots from results."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from socialzoo.experiments.evaluation import EvalSetting, build, evaluate, read_episodes
from socialzoo.experiments.plots import plot_results

ROOT = Path(__file__).resolve().parents[1]
ENV = {"scenario": "cc", "human_model": "sfm", "n_humans": 4}


def test_every_policy_faces_the_identical_episodes():
    first, _ = build(EvalSetting("bp", ENV))
    second, _ = build(EvalSetting("ssp", ENV))
    a, _ = first.reset(seed=1003)
    b, _ = second.reset(seed=1003)
    for agent in a:
        np.testing.assert_array_equal(a[agent], b[agent])


def test_rows_carry_setting_seed_and_metrics(tmp_path):
    summary = evaluate(EvalSetting("ssp", ENV, trials=3), tmp_path, progress=False)
    rows = read_episodes(tmp_path / "episodes.csv")
    assert [r["seed"] for r in rows] == [1000, 1001, 1002]
    assert all(r["policy"] == "ssp" and r["human_model"] == "sfm" for r in rows)
    assert summary["episodes"] == 3
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["metrics"]["success"]["count"] == 3
    assert 0.0 <= saved["metrics"]["success"]["mean"] <= 1.0


def test_rows_and_summary_carry_the_crowd_metrics(tmp_path):
    from socialzoo.experiments.evaluation import run_episode
    from socialzoo.metrics.crowd import CROWD_METRICS, aggregate_crowd, crowd_metrics

    summary = evaluate(EvalSetting("bp", ENV, trials=2), tmp_path, progress=False)
    rows = read_episodes(tmp_path / "episodes.csv")
    env, policy = build(EvalSetting("bp", ENV))
    _, record = run_episode(env, policy, seed=1001)
    expected = crowd_metrics(record, robot=True)
    for key in CROWD_METRICS:  # the CSV row is the episode's crowd_metrics
        np.testing.assert_allclose(rows[1][key], expected[key], equal_nan=True)
    assert 0.0 <= rows[1]["human_success"] <= 1.0
    assert summary["crowd"] == aggregate_crowd(rows)
    assert summary["crowd"]["episodes"] == 2.0
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["crowd"]["human_arrival"] == pytest.approx(summary["crowd"]["human_arrival"])


def test_resume_after_interruption_gives_identical_aggregates(tmp_path):
    full = evaluate(EvalSetting("bp", ENV, trials=6), tmp_path / "full", progress=False)
    evaluate(EvalSetting("bp", ENV, trials=2), tmp_path / "resumed", progress=False)
    # an interrupted run leaves a partial CSV; a rerun finishes only the missing trials
    resumed = evaluate(EvalSetting("bp", ENV, trials=6), tmp_path / "resumed", progress=False)
    assert resumed == full
    rows = read_episodes(tmp_path / "resumed" / "episodes.csv")
    assert sorted(r["trial"] for r in rows) == list(range(6))


def test_bad_config_fails_before_any_episode(tmp_path):
    with pytest.raises(ValueError, match="unknown robot policy"):
        evaluate(EvalSetting("nope", ENV, trials=1), tmp_path, progress=False)
    with pytest.raises(ValueError, match="unknown scenario"):
        evaluate(EvalSetting("bp", {**ENV, "scenario": "mall"}, trials=1), tmp_path,
                 progress=False)
    with pytest.raises(ValueError, match="trials"):
        EvalSetting("bp", ENV, trials=-1)
    assert not (tmp_path / "episodes.csv").exists()


@pytest.mark.slow
def test_evaluate_cli_multirun_then_plots(tmp_path):
    sweep = tmp_path / "sweep"
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "--multirun", "policy=bp,ssp",
           "n_humans=2,4", "human_model=sfm", "trials=2", "workers=1", "progress=false",
           f"hydra.sweep.dir={sweep}"]
    subprocess.run(cmd, check=True, cwd=tmp_path, capture_output=True, timeout=600)
    csvs = sorted(sweep.rglob("episodes.csv"))
    assert len(csvs) == 4
    assert (csvs[0].parent / "config.yaml").exists()
    figures = plot_results(sweep, tmp_path / "figures")
    names = {p.name for p in figures}
    assert "density_cc_sfm.png" in names and "density_cc_sfm.pdf" in names
    assert all(p.stat().st_size > 1000 for p in figures)


def test_training_box_plots_appear_for_trained_policies(tmp_path):
    from socialzoo.experiments.plots import training_box_figures

    base = {"policy": "sarl", "scenario": "cc", "human_model": "sfm", "n_humans": 5,
            "noise": 0.0, "success": 1.0, "time_to_goal": 12.0, "path_length": 14.0,
            "average_speed": 1.0, "space_compliance": 0.9, "average_acceleration": 0.1,
            "min_distance": 0.3}
    rows = [{**base, "train_human_model": m, "time_to_goal": 12.0 + k}
            for k, m in enumerate(["orca", "sfm", "hsfm"] * 3)]
    paths = training_box_figures(rows, tmp_path)
    assert {p.name for p in paths} >= {"boxplot_training_time_to_goal.png"}
    assert training_box_figures([{**base, "train_human_model": ""}], tmp_path) == []


def test_density_curves_run_in_increasing_crowd_size():
    import matplotlib.pyplot as plt

    from socialzoo.experiments.plots import FIGURE_METRICS, _curve_grid, _group

    rows = [{**dict.fromkeys(FIGURE_METRICS, 0.5), "policy": "bp", "n_humans": n,
             "success": 1.0 - n / 50} for n in (25, 5, 15, 10, 20)]
    assert [k for k, in _group(rows, "n_humans")] == [5, 10, 15, 20, 25]  # not "10" < "5"
    fig = _curve_grid(rows, "n_humans", "number of humans", "t")
    line = fig.axes[0].get_lines()[0]
    assert list(line.get_xdata()) == [5.0, 10.0, 15.0, 20.0, 25.0]
    np.testing.assert_allclose(line.get_ydata(), [0.9, 0.8, 0.7, 0.6, 0.5])
    plt.close(fig)
    assert list(_group([{"k": "pt"}, {"k": "cc"}, {"k": 3}], "k")) == [(3,), ("cc",), ("pt",)]


def test_figure_bands_of_rates_stay_inside_zero_and_one():
    """A rate's band is its Wilson interval: 9 successes of 10 give [0.596, 0.982]
    (Wilson's formula by hand), where mean ± t half-width would reach 1.126; other metrics
    keep the t interval."""
    import numpy as np

    from socialzoo.experiments.plots import mean_band

    mean, low, high = mean_band(np.array([1.0] * 9 + [0.0]), "success")
    z = 1.959963984540054
    centre, half = (0.9 + z * z / 20) / (1 + z * z / 10), \
        z * np.sqrt(0.9 * 0.1 / 10 + z * z / 400) / (1 + z * z / 10)
    assert mean == pytest.approx(0.9)
    assert (low, high) == pytest.approx((centre - half, centre + half))
    assert 0.59 < low < 0.60 and 0.98 < high < 0.99
    mean, low, high = mean_band(np.array([1.0] * 9 + [0.0]), "time_to_goal")
    assert high == pytest.approx(0.9 + 2.262157 * np.sqrt(0.1 / 10), rel=1e-5) and high > 1
    assert all(np.isnan(mean_band(np.array([]), "success")))
