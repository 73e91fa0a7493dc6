"""``python -m socialzoo.realism``: evaluate and calibrate on a synthetic data directory;
the shipped calibrated human models load wherever a human model does."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from socialzoo.realism.cli import load_params, main
from socialzoo.sim import make_model

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "conf" / "human_model").glob("*_ethucy.yaml"))


def _scene_file(path: Path, offset: float) -> None:
    """Two pedestrians crossing, 22 frames each, plus a short track."""
    rows = []
    for f in range(22):
        rows.append((10 * f, 1, offset + 0.4 * f, 0.0))
        rows.append((10 * f, 2, offset + 4.0, -4.0 + 0.45 * f))
    rows += [(10 * f, 3, offset + 2.0, 1.0) for f in range(5, 12)]
    path.write_text("".join(f"{f}\t{i}\t{x:.3f}\t{y:.3f}\n" for f, i, x, y in rows))


@pytest.fixture()
def data_dir(tmp_path):
    _scene_file(tmp_path / "biwi_eth.txt", 0.0)
    _scene_file(tmp_path / "crowds_zara01.txt", 1.0)
    return tmp_path


def test_evaluate_prints_the_table_and_writes_json(data_dir, tmp_path, capsys):
    out = tmp_path / "cv.json"
    assert main(["evaluate", "--data", str(data_dir), "--model", "constant_velocity",
                 "--scenes", "eth,zara1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "constant_velocity (replayed)" in printed and "overall" in printed
    result = json.loads(out.read_text())
    assert set(result["scenes"]) == {"eth", "zara1"}
    for figures in [*result["scenes"].values(), result["overall"]]:
        assert figures["ade"] >= 0.0 and figures["fde"] >= 0.0
    assert result["scenes"]["eth"]["windows"] == 6  # 2 pedestrians x 3 start frames
    assert result["overall"]["ade"] == pytest.approx(
        np.mean([result["scenes"][s]["ade"] for s in ("eth", "zara1")]))
    # pedestrian 1 walks straight at constant speed, pedestrian 2 too: CV is exact
    assert result["overall"]["ade"] < 1e-3  # (coordinates written with 1 mm precision)
    out = tmp_path / "sfm.json"
    assert main(["evaluate", "--data", str(data_dir), "--model", "sfm", "--scenes", "eth",
                 "--set", "tau=0.8", "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["params"]["tau"] == 0.8 and result["params"]["A"] == 2000.0
    assert result["scenes"]["eth"]["ade"] > 0.0


def test_calibrate_writes_the_fit_its_test_scores_and_a_human_model(data_dir, tmp_path):
    out = tmp_path / "fit.json"
    config = tmp_path / "sfm_test.yaml"
    assert main(["calibrate", "--data", str(data_dir), "--model", "sfm", "--scenes",
                 "eth,zara1", "--test-scene", "eth", "--fit", "tau,A", "--budget", "6",
                 "--out", str(out), "--config", str(config)]) == 0
    fit = json.loads(out.read_text())
    assert fit["train_scenes"] == ["zara1"] and fit["test_scene"] == "eth"
    assert fit["evaluations"] <= 6 + 1 and set(fit["params"]) == {"tau", "A"}
    assert fit["objective"] <= fit["objective_start"]
    for key in ("default", "calibrated"):
        assert set(fit["test"][key]["scenes"]) == {"eth"}
    assert fit["test"]["calibrated"]["params"]["tau"] == fit["params"]["tau"]
    loaded = OmegaConf.load(config)
    assert loaded.name == "sfm" and dict(loaded.params) == fit["params"]
    assert load_params(str(config)) == fit["params"] == load_params(str(out))


def test_bad_command_lines(data_dir):
    with pytest.raises(SystemExit):
        main(["evaluate", "--data", str(data_dir), "--model", "nope"])
    with pytest.raises(ValueError, match="NAME=VALUE"):
        main(["evaluate", "--data", str(data_dir), "--model", "sfm", "--scenes", "eth",
              "--set", "tau"])
    with pytest.raises(SystemExit):
        main(["calibrate", "--data", str(data_dir), "--model", "sfm", "--scenes", "zara1",
              "--test-scene", "eth", "--out", "x.json"])


@pytest.mark.skipif(not SHIPPED, reason="no calibrated human models shipped yet")
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_calibrated_models_load_everywhere(path):
    from socialzoo.envs import EnvConfig

    cfg = OmegaConf.load(path)
    params = OmegaConf.to_container(cfg.params)
    assert make_model(cfg.name, params).params[next(iter(params))] == next(iter(params.values()))
    fit = json.loads((ROOT / "docs" / "realism" / "results" / f"fit_{cfg.name}_all.json")
                     .read_text())
    assert params == {**fit["fixed"], **fit["params"]}  # the committed fit (and its fixed)
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        train = compose(config_name="train", overrides=[f"human_model={path.stem}"])
    env = EnvConfig.from_kwargs(n_humans=3, human_model=train.human_model.name,
                                human_model_params=OmegaConf.to_container(
                                    train.human_model.params))
    assert env.human_models == (cfg.name,) * 3
