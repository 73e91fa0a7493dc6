"""The recipes of ``examples/`` run, at tiny scale, where their libraries install beside
socialzoo's (the ``[sb3]`` extra, torchrl); RLlib and BenchMARL's Experiment need their own
environments and are skipped here with the reason (checked by hand, versions in each
script's docstring)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning", "ignore::FutureWarning")


def load(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested_here():
    tested = {"sb3_ppo_gym", "supersuit_sb3_learned_crowd", "torchrl_mappo", "benchmarl_task",
              "rllib_parallel_pettingzoo"}
    assert {p.stem for p in EXAMPLES.glob("*.py")} == tested


def test_sb3_ppo_gym():
    pytest.importorskip("stable_baselines3")
    rate = load("sb3_ppo_gym").main(["--timesteps", "512", "--episodes", "2"])
    assert rate in (0.0, 0.5, 1.0)


def test_supersuit_sb3_learned_crowd():
    pytest.importorskip("supersuit")
    pytest.importorskip("stable_baselines3")
    result = load("supersuit_sb3_learned_crowd").main(["--timesteps", "240", "--episodes", "1"])
    assert 0.0 <= result["human_success"] <= 1.0 and result["robot_success"] in (0.0, 1.0)


def test_torchrl_mappo():
    mean_return = load("torchrl_mappo").main(["--iterations", "1", "--frames", "60"])
    assert math.isfinite(mean_return)  # 60 frames = one whole 15 s episode


def test_benchmarl_task_envs():
    module = load("benchmarl_task")
    crowd = module.check("CROWD")
    assert list(crowd["groups"]) == ["human"] and crowd["state"] == (8, 50)
    both = module.check("ROBOT_CROWD")
    assert both["observation"] == {"robot": (1, 9 + 35), "human": (5, 16 + 28)}
    with pytest.raises(ValueError, match="continuous"):
        module.socialzoo_task().get_env_fun(1, False, 0, "cpu")


def test_benchmarl_experiment():
    pytest.importorskip("benchmarl.experiment",
                        reason="BenchMARL 1.5 pins torchrl<0.12: its own environment")
    load("benchmarl_task").main(["--frames", "120"])


def test_rllib():
    pytest.importorskip("ray.rllib", reason="RLlib pins its own gymnasium: its own environment")
    load("rllib_parallel_pettingzoo").main(["--iterations", "1"])
