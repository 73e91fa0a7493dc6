"""benchmarks/precision_learning.py: a bfloat16-trained policy against float32 runs of its
setting, refusing checkpoints that are not what they are given as."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import load_benchmark

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "checkpoints/sarl_hs_hsfm_n5_s0/best.pt"


def _module():
    return load_benchmark("precision_learning")


def _info(name, precision="float32", **setting):
    base = {"policy": "sarl", "scenario": "hs", "human_model": "hsfm", "n_humans": 5,
            "robot_visible": False, "human_dt": 0.0125}
    return {"checkpoint": name, "precision": precision, "episode": 9000,
            "setting": {**base, **setting}}


def test_checkpoints_must_be_what_they_are_given_as():
    pl = _module()
    pl.check_comparable([_info("a"), _info("b", "bfloat16")], ["float32", "bfloat16"])
    with pytest.raises(ValueError, match="b was trained in float32, given as bfloat16"):
        pl.check_comparable([_info("a"), _info("b")], ["float32", "bfloat16"])
    with pytest.raises(ValueError, match="compare runs of one training setting"):
        pl.check_comparable([_info("a"), _info("b", "bfloat16", human_model="orca")],
                            ["float32", "bfloat16"])


def test_a_shipped_checkpoint_describes_itself_and_finds_its_curve(tmp_path):
    pl = _module()
    info = pl.describe(SHIPPED, pl.load_checkpoint(SHIPPED))
    assert info["precision"] == "float32"
    assert info["setting"] == _info("x")["setting"]
    curve = pl.validation_curve(SHIPPED)  # validation.csv beside the shipped best.pt
    assert curve and curve[0]["episode"] == 0.0 and 0.0 <= curve[-1]["success"] <= 1.0
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "validation.csv").write_text("episode,success,return\n0,0.5,0.1\n1000,,0.2\n")
    assert pl.validation_curve(run / "checkpoints" / "best.pt") == [
        {"episode": 0.0, "success": 0.5, "return": 0.1}, {"episode": 1000.0, "return": 0.2}]
    assert pl.validation_curve(tmp_path / "elsewhere" / "best.pt") == []
