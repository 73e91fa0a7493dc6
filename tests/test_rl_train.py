"""train.py end to end (tiny configs), resume equivalence, checkpoints, config errors."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir

from socialzoo.envs import EnvConfig
from socialzoo.networks.checkpoint import FORMAT_VERSION, load_checkpoint, save_checkpoint
from socialzoo.policies import make_policy
from socialzoo.rl.trainer import ILSettings, RLSettings, Trainer, TrainSettings

ROOT = Path(__file__).resolve().parents[1]
TINY = ["scenario=cc", "human_model=sfm", "n_humans=2", "il.episodes=4", "il.epochs=2",
        "il.slots=4", "train.episodes=20", "train.batches_per_episode=5",
        "train.batch_size=16", "train.val_interval=10", "train.val_episodes=2",
        "final_eval_episodes=2", "+env.time_limit=25.0", "progress=false"]


def _run(script, args, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, str(ROOT / script), *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.mark.slow
def test_train_smoke_run_and_evaluate_the_checkpoint(tmp_path):
    run = tmp_path / "run"
    out = _run("train.py", [*TINY, f"hydra.run.dir={run}"], tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    for name in ("config.yaml", "checkpoints/best.pt", "checkpoints/last.pt",
                 "checkpoints/il.pt", "episodes.csv",
                 "validation.csv", "il.csv", "il_summary.json", "summary.json"):
        assert (run / name).exists(), name
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        pass
    else:
        assert any((run / "tensorboard").iterdir())
    rows = _rows(run / "episodes.csv")
    assert [int(r["episode"]) for r in rows] == list(range(20))
    assert {r["outcome"] for r in rows} <= {"success", "collision", "timeout"}
    assert float(rows[0]["epsilon"]) == 0.5
    assert [int(r["episode"]) for r in _rows(run / "validation.csv")] == [0, 10]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["episodes"] == 20 and summary["final_evaluation"]["episodes"] == 2
    last = load_checkpoint(run / "checkpoints/last.pt")
    assert last["episode"] == 20 and last["policy"] == "sarl"
    assert last["config"]["train"]["episodes"] == 20 and last["training"]["memory"]["length"] > 0
    assert load_checkpoint(run / "checkpoints/best.pt")["training"] is None
    # the checkpoint drives evaluate.py, in another scenario and crowd size
    ev = tmp_path / "eval"
    out = _run("evaluate.py", ["policy=sarl", f"checkpoint={run / 'checkpoints/best.pt'}",
                               "scenario=pt", "n_humans=3", "trials=2", "workers=1",
                               "save_episodes=1", "progress=false", f"hydra.run.dir={ev}"],
               tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert json.loads((ev / "summary.json").read_text())["episodes"] == 2
    assert (ev / "episodes/trial_000.png").stat().st_size > 0  # with SARL's attention drawn


def _settings(episodes, **train):
    env = EnvConfig(scenario="cc", scenario_params={"circle_radius": 3.0}, human_model="sfm",
                    n_humans=2, robot_visible=False, reward_mode="lookahead",
                    action_type="discrete", human_dt=0.0125, time_limit=12.0)
    options = dict(episodes=episodes, batches_per_episode=4, batch_size=16, val_interval=2,
                   val_episodes=1, checkpoint_interval=100, **train)
    return TrainSettings(policy="sarl", env=env, seed=3,
                         il=ILSettings(episodes=3, epochs=1, slots=3),
                         train=RLSettings(**options), final_eval_episodes=0)


def _curve(run):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in _rows(run / "episodes.csv")]


@pytest.mark.slow
@pytest.mark.parametrize("collector,lag", [("process", 1), ("inline", 0)])
def test_resume_gives_the_same_curve(tmp_path, collector, lag):
    straight, split = tmp_path / "straight", tmp_path / "split"
    config = {"run": "resume-test"}
    Trainer(_settings(5, collector=collector, policy_lag=lag), straight, config=config,
            progress=False, tensorboard=False).run()
    Trainer(_settings(2, collector=collector, policy_lag=lag), split, config=config,
            progress=False, tensorboard=False).run()
    Trainer(_settings(5, collector=collector, policy_lag=lag), split, config=config,
            progress=False, tensorboard=False).run(resume=True)
    assert _curve(straight) == _curve(split)
    assert len(_curve(straight)) == 5
    assert _rows(straight / "validation.csv") == _rows(split / "validation.csv")
    a = load_checkpoint(straight / "checkpoints/last.pt")
    b = load_checkpoint(split / "checkpoints/last.pt")
    for key in a["weights"]:
        assert torch.equal(a["weights"][key], b["weights"][key]), key
    assert torch.equal(a["training"]["optimizer"]["buffer"], b["training"]["optimizer"]["buffer"])
    assert a["training"]["memory"]["length"] == b["training"]["memory"]["length"] > 0
    assert all(r["loss"] != "" for r in _curve(straight))  # the updates did run


def test_resume_refuses_other_options(tmp_path):
    Trainer(_settings(1, collector="inline", policy_lag=0), tmp_path, config={"seed": 3},
            progress=False, tensorboard=False).run()
    with pytest.raises(ValueError, match="seed"):
        Trainer(_settings(2, collector="inline", policy_lag=0), tmp_path, config={"seed": 4},
                progress=False, tensorboard=False).run(resume=True)


def _compose(*overrides):
    sys.path.insert(0, str(ROOT))
    try:
        import train
    finally:
        sys.path.remove(str(ROOT))
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose(config_name="train", overrides=list(overrides))
    return train.settings_from_config(cfg)


def test_config_defaults_and_errors():
    s = _compose()
    assert (s.policy, s.env.scenario, s.env.human_model, s.env.n_humans) == \
        ("sarl", "hs", "hsfm", 5)
    assert (s.il.episodes, s.il.epochs, s.train.episodes, s.train.capacity) == \
        (3000, 50, 10000, 100_000)
    assert s.env.robot_visible is False and s.env.reward_mode == "lookahead"
    cadrl = _compose("policy=cadrl")
    assert cadrl.env.n_humans == 1 and cadrl.network == {"mlp_dims": [150, 100, 100, 1]}
    with pytest.raises(ValueError, match="at most 1 human"):
        _compose("policy=cadrl", "n_humans=3").validate()
    with pytest.raises(ValueError, match="not trainable"):
        _compose("policy=bp")
    with pytest.raises(ValueError, match="unknown train option"):
        _compose("+train.bogus=1")
    with pytest.raises(ValueError, match="targets"):
        _compose("train.targets=later").validate()
    with pytest.raises(ValueError, match="reward_mode='lookahead'"):
        _compose("env.reward_mode=substeps").validate()


def test_checkpoint_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        make_policy("sarl", checkpoint=str(tmp_path / "missing.pt"))
    with pytest.raises(ValueError, match="checkpoint=PATH"):
        make_policy("sarl")
    from socialzoo.networks.cadrl import CADRLValueNet

    payload = {"policy": "cadrl", "network": {"kind": "cadrl", "dims": {}},
               "weights": CADRLValueNet().state_dict(), "episode": 0}
    good = tmp_path / "cadrl.pt"
    save_checkpoint(good, payload)
    policy = make_policy("cadrl", checkpoint=str(good))
    policy.reset(EnvConfig(n_humans=4))
    obs = {"robot": torch.zeros(9).numpy(), "humans": torch.ones(4, 7).numpy()}
    obs["robot"][4:6] = (0.0, 5.0)
    obs["robot"][6:8] = (0.3, 1.0)
    assert policy.act(obs).shape == (2,)
    with pytest.raises(ValueError, match="not 'sarl'"):
        make_policy("sarl", checkpoint=str(good))
    data = torch.load(good, weights_only=True)
    old = tmp_path / "old.pt"
    torch.save({**data, "format_version": FORMAT_VERSION + 1}, old)
    with pytest.raises(ValueError, match="format version"):
        make_policy("cadrl", checkpoint=str(old))
    layout = tmp_path / "layout.pt"
    torch.save({**data, "observation_layout": {"robot_features": ["px"]}}, layout)
    with pytest.raises(ValueError, match="observation layout"):
        make_policy("cadrl", checkpoint=str(layout))
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    with pytest.raises(ValueError, match="not a socialzoo checkpoint"):
        make_policy("cadrl", checkpoint=str(junk))
    # an imitation warm start of another layout / network is refused before anything runs
    settings = _settings(1, collector="inline", policy_lag=0)
    settings.il.checkpoint = str(layout)
    with pytest.raises(ValueError, match="observation layout"):
        Trainer(settings, tmp_path / "run", progress=False, tensorboard=False)
    settings.il.checkpoint = str(good)
    with pytest.raises(ValueError, match="holds the network"):
        Trainer(settings, tmp_path / "run", progress=False, tensorboard=False)


def test_imitation_warm_start_from_a_checkpoint(tmp_path):
    first = _settings(1, collector="inline", policy_lag=0)
    Trainer(first, tmp_path / "a", progress=False, tensorboard=False).run()
    il = load_checkpoint(tmp_path / "a/checkpoints/il.pt")
    second = _settings(1, collector="inline", policy_lag=0)
    second.il.checkpoint = str(tmp_path / "a/checkpoints/il.pt")
    trainer = Trainer(second, tmp_path / "b", progress=False, tensorboard=False)
    trainer.run()
    warm = load_checkpoint(tmp_path / "b/checkpoints/il.pt")
    for key, value in il["weights"].items():
        assert torch.equal(warm["weights"][key], value)
    assert not (tmp_path / "b/il.csv").exists()  # no demonstrations were collected


def test_at_sample_targets_and_cadrl_run(tmp_path):
    settings = _settings(2, collector="inline", policy_lag=0, targets="at_sample")
    Trainer(settings, tmp_path / "sarl", progress=False, tensorboard=False).run()
    memory = load_checkpoint(tmp_path / "sarl/checkpoints/last.pt")["training"]["memory"]
    assert memory["targets"] == "at_sample" and memory["length"] > 0
    assert set(memory["data"]) >= {"state", "value", "reward", "next_state", "terminal"}
    assert all(r["loss"] != "" for r in _rows(tmp_path / "sarl/episodes.csv"))
    cadrl = _settings(2, collector="inline", policy_lag=0)
    cadrl.policy, cadrl.max_training_humans = "cadrl", 1
    cadrl.env = cadrl.env.replace(n_humans=1)
    Trainer(cadrl, tmp_path / "cadrl", progress=False, tensorboard=False).run()
    policy = make_policy("cadrl", checkpoint=str(tmp_path / "cadrl/checkpoints/best.pt"))
    policy.reset(EnvConfig(n_humans=7, action_type="discrete"))
    obs = {"robot": torch.zeros(9).numpy(), "humans": torch.randn(7, 7).numpy()}
    obs["robot"][4:8] = (0.0, 5.0, 0.3, 1.0)
    obs["humans"][:, 4] = 0.3
    assert 0 <= int(policy.act(obs)) < 81  # trained with 1 human, acts among 7


def test_config_of_the_lstm_rl_policies():
    ac = _compose("policy=lstm_rl")
    assert (ac.policy, ac.env.n_humans, ac.ac.epochs, ac.ac.episodes_per_batch) == \
        ("lstm_rl", 5, 4, 16)
    assert ac.network == {"lstm_hidden_dim": 50, "mlp_dims": [150, 100, 100], "n_actions": 81}
    ac.validate()
    with pytest.raises(ValueError, match="unknown ac option"):
        _compose("policy=lstm_rl", "+ac.bogus=1")
    value = _compose("policy=lstm_rl_value")
    assert value.policy == "lstm_rl_value" and value.env.n_humans == 5
    value.validate()


def test_config_with_a_per_human_crowd():
    s = _compose("n_humans=3", "+env.human_model=[orca,sfm,hsfm]", "il.demonstrator=orca")
    assert s.env.human_models == ("orca", "sfm", "hsfm")
    s.validate()
