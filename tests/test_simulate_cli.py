"""End-to-end smoke run of the main job (``simulate.py``) and of ``simulate_crowd``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from socialzoo.crowd import simulate_crowd, substeps_per_step

ROOT = Path(__file__).resolve().parents[1]


def test_simulate_cli_writes_trajectory_figure_and_config(tmp_path):
    run_dir = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "simulate.py"), "scenario=pt", "human_model=sfm",
           "n_humans=4", "duration=3", "seed=3", f"hydra.run.dir={run_dir}"]
    subprocess.run(cmd, check=True, cwd=tmp_path, capture_output=True, timeout=300)
    data = np.load(run_dir / "trajectory.npz")
    assert data["position"].shape == (13, 4, 2)  # 3 s at 0.25 s + the start
    assert np.all(np.isfinite(data["position"]))
    assert (run_dir / "trajectory.png").stat().st_size > 10_000
    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert config["scenario"]["name"] == "pt" and config["n_humans"] == 4


def test_simulate_crowd_is_reproducible_and_respawns_in_pt():
    first = simulate_crowd("pt", "hsfm", n_humans=6, duration=15.0, seed=5)
    second = simulate_crowd("pt", "hsfm", n_humans=6, duration=15.0, seed=5)
    np.testing.assert_array_equal(first["position"], second["position"])
    assert first["respawned"].any()  # humans walking to x = -10 respawn behind the crowd
    jumped = first["respawned"][1:]
    assert np.all(first["position"][1:][jumped][:, 0] >= 7.0)
    other = simulate_crowd("pt", "hsfm", n_humans=6, duration=15.0, seed=6)
    assert not np.array_equal(first["position"], other["position"])


@pytest.mark.parametrize("robot_step, dt", [(0.25, 0.03), (0.0, 0.01), (0.25, -1.0)])
def test_substep_count_rejects_bad_timing(robot_step, dt):
    with pytest.raises(ValueError):
        substeps_per_step(robot_step, dt)


def test_simulate_crowd_names_unknown_scenario_and_model():
    with pytest.raises(ValueError, match="unknown scenario 'square'"):
        simulate_crowd("square")
    with pytest.raises(ValueError, match="unknown motion model 'boids'"):
        simulate_crowd("cc", "boids")
