"""Shipping a finished train.py run: best.pt, validation.csv and a generated model card."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from socialzoo.experiments import study
from socialzoo.experiments.model_card import model_card, ship
from socialzoo.policies import make_policy

SARL = Path(__file__).resolve().parents[1] / "checkpoints" / "sarl_hs_hsfm_n5_s0" / "best.pt"


def _run(tmp_path: Path, name: str = "sarl_cc_sfm_n5_s0", scale: float = 0.05,
         best_episode: int = 400, commit: str | None = None) -> Path:
    """A finished run directory as train.py leaves it (with a real SARL checkpoint)."""
    run = tmp_path / "train" / name
    (run / "checkpoints").mkdir(parents=True)
    shutil.copyfile(SARL, run / "checkpoints" / "best.pt")
    OmegaConf.save(OmegaConf.create({
        "scenario": {"name": "cc"}, "human_model": {"name": "sfm"}, "policy": {"name": "sarl"},
        "n_humans": 5, "seed": 3, "scale": scale,
        "env": {"robot_visible": False, "reward_mode": "lookahead", "human_dt": 0.0125},
        "il": {"episodes": 150, "epochs": 50, "lr": 0.01},
        "train": {"episodes": 500, "epsilon_start": 0.5, "epsilon_end": 0.1,
                  "epsilon_decay": 200, "lr": 0.001, "momentum": 0.9,
                  "batches_per_episode": 100, "batch_size": 100,
                  "target_update_interval": 50},
        **({"study_commit": commit} if commit else {})}), run / "config.yaml")
    (run / "summary.json").write_text(json.dumps({
        "policy": "sarl", "episodes": 500, "best_validation_return": 0.1234,
        "best_episode": best_episode,
        "final_evaluation": {"episodes": 5, "success": 0.8, "collision": 0.2, "timeout": 0.0,
                             "return": 0.1, "time_to_goal": 21.25},
        "timings_s": {"il_collect": 30.0, "il_train": 30.0, "rl_update": 540.0,
                      "total_this_session": 100.0, "cpu_steal_fraction_this_session": 0.1}}))
    (run / "validation.csv").write_text(
        "episode,success,collision,timeout,return,time_to_goal\n"
        "0,0.6,0.4,0.0,0.05,25.0\n400,1.0,0.0,0.0,0.1234,20.5\n")
    return run


def test_model_card_states_setting_reduced_schedule_and_results(tmp_path):
    card = model_card(_run(tmp_path), "checkpoints/study/sarl_cc_sfm_n5_s0")
    assert card.startswith("# SARL, trained in CC with 5 SFM humans (seed 3)")
    assert "checkpoint=checkpoints/study/sarl_cc_sfm_n5_s0/best.pt" in card
    assert "**reduced schedule (study scale 0.05)**: 150 imitation episodes" in card
    assert "500 RL episodes (reference 10,000)" in card
    assert "robot invisible to the humans" in card
    assert "10.0 min of training" in card  # 30 + 30 + 540 s; the session total is not added
    assert "the weights of RL episode 400, best validation return 0.123" in card
    assert "success 0.80, collision 0.20" in card and "time to goal 21.2 s" in card
    assert "| 400 | 1.00 | 0.00 | 0.00 | 0.123 | 20.5 |" in card
    assert "commit" not in card  # the run's config names none
    assert "human substep 0.0125 s." in card and "bfloat16" not in card
    run = _run(tmp_path, "bf16")
    config = OmegaConf.load(run / "config.yaml")
    config.train.precision = "bfloat16"
    OmegaConf.save(config, run / "config.yaml")
    assert "human substep 0.0125 s; optimizer batches in bfloat16 " \
        "(`+train.precision=bfloat16`), action selection in float32." in model_card(run, "x")
    full = model_card(_run(tmp_path, "full", scale=1.0, best_episode=0, commit="83b0656"), "x")
    assert "**the reference schedule**" in full and "imitation-learning weights" in full
    assert "Trained at commit `83b0656`" in full
    # no study_commit in the config: the code version the run's identity.json recorded
    run = _run(tmp_path, "identity", scale=1.0)
    (run / "identity.json").write_text(json.dumps(
        {"code_version": "socialzoo 0.1.0 (git 46195ac)"}))
    assert "Trained at commit `46195ac` (the code version in the run's `identity.json`)" \
        in model_card(run, "x")


def test_ship_copies_a_loadable_policy_and_skips_unfinished_runs(tmp_path):
    run = _run(tmp_path)
    unfinished = tmp_path / "train" / "sarl_pt_sfm_n5_s0"
    (unfinished / "checkpoints").mkdir(parents=True)
    (unfinished / "config.yaml").write_text("seed: 0\n")
    with pytest.raises(FileNotFoundError, match="summary.json"):
        ship(unfinished, tmp_path / "nowhere")
    assert not (tmp_path / "nowhere").exists()
    shipped = study.ship_runs([tmp_path / "train"], tmp_path / "out")
    assert shipped == [tmp_path / "out" / run.name]
    dest = shipped[0]
    assert sorted(p.name for p in dest.iterdir()) == ["MODEL_CARD.md", "best.pt",
                                                      "validation.csv"]
    policy = make_policy("sarl", checkpoint=str(dest / "best.pt"))
    assert policy.network_kind == "sarl"
    assert study.main(["ship", str(run), "--out", str(tmp_path / "cli")]) == 0
    assert (tmp_path / "cli" / run.name / "MODEL_CARD.md").is_file()
    assert study.main(["ship", str(tmp_path / "missing"), "--out", str(tmp_path)]) == 2


def _episode(trial, success, time_to_goal, scenario="cc", n_humans=5):
    return {"trial": trial, "scenario": scenario, "human_model": "hsfm", "n_humans": n_humans,
            "noise": 0.0, "robot_visible": True, "success": success,
            "collision": 0.0, "timeout": 1.0 - success, "time_to_goal": time_to_goal,
            "path_length": time_to_goal - 1.0, "discounted_return": 0.1 * success,
            "space_compliance": 0.9 if success else float("nan")}


def test_test_table_is_generated_from_the_episodes():
    from socialzoo.experiments.model_card import test_table

    rows = [_episode(0, 1.0, 10.0), _episode(1, 0.0, float("nan")),
            _episode(0, 1.0, 12.0, scenario="pt"), _episode(0, 1.0, 20.0, n_humans=25)]
    lines = test_table(rows).splitlines()
    assert lines[2:] == [  # CC before PT, crowds in increasing size
        "  | CC | 5 | HSFM | 0 | 0.50 (1/2) | 0.00 | 0.50 | 10.0 | 9.0 | 0.050 | 0.90 |",
        "  | CC | 25 | HSFM | 0 | 1.00 (1/1) | 0.00 | 0.00 | 20.0 | 19.0 | 0.100 | 0.90 |",
        "  | PT | 5 | HSFM | 0 | 1.00 (1/1) | 0.00 | 0.00 | 12.0 | 11.0 | 0.100 | 0.90 |"]
    failed = test_table([_episode(0, 0.0, float("nan"))]).splitlines()[2]
    assert "| 0.00 (0/1) |" in failed and failed.endswith("| – | – | 0.000 | – |")
    with pytest.raises(ValueError, match="at least one setting"):
        test_table([])


def test_a_cards_test_table_is_replaced_not_repeated_and_survives_shipping(tmp_path):
    from socialzoo.experiments.model_card import TABLE_END, TABLE_START, test_table, with_test_table

    run = _run(tmp_path)
    dest = ship(run, tmp_path / "out" / run.name)
    card = dest / "MODEL_CARD.md"
    first = with_test_table(card.read_text(), test_table([_episode(0, 1.0, 10.0)]), "here")
    assert first.count(TABLE_START) == 1 and "generated: test results from here by" in first
    second = with_test_table(first, test_table([_episode(0, 0.0, float("nan"))]))
    assert second.count(TABLE_START) == second.count(TABLE_END) == 1
    assert "0.00 (0/1)" in second and "1.00 (1/1)" not in second
    card.write_text(second)
    ship(run, dest)  # shipping again rewrites the card but keeps the report's table
    assert "0.00 (0/1)" in card.read_text()
    assert card.read_text().startswith("# SARL, trained in CC with 5 SFM humans (seed 3)")


def test_a_card_never_names_a_machine_path(tmp_path, monkeypatch):
    from socialzoo.experiments.model_card import _run_label

    monkeypatch.chdir(tmp_path)
    assert _run_label(tmp_path / "runs" / "train" / "a") == "runs/train/a"
    outside = Path("/elsewhere/work/runs/study/train/sarl_hs_orca_n5_s0")
    assert _run_label(outside) == "runs/study/train/sarl_hs_orca_n5_s0"
    assert _run_label(Path("/elsewhere/sarl_run")) == "sarl_run"
