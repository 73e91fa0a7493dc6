"""Evaluate a robot policy on the study's test protocol (Hydra).

    python evaluate.py policy=ssp scenario=pt human_model=sfm n_humans=15
    python evaluate.py --multirun policy=bp,ssp,orca scenario=cc,pt \
        human_model=orca,sfm,hsfm n_humans=5,10,15,20,25

Writes ``episodes.csv``, ``summary.json`` and the resolved ``config.yaml`` into the run
directory (``hydra.run.dir`` / ``hydra.sweep.dir``); re-running the same command resumes,
running only the trials that are missing.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from socialzoo.evaluation import EvalSetting, evaluate
from socialzoo.io import atomic_write_text

log = logging.getLogger(__name__)


def setting_from_config(cfg: DictConfig) -> EvalSetting:
    env = {
        "scenario": cfg.scenario.name,
        "scenario_params": OmegaConf.to_container(cfg.scenario.params),
        "human_model": cfg.human_model.name,
        "human_model_params": OmegaConf.to_container(cfg.human_model.params),
        "n_humans": cfg.n_humans,
        "noise": float(cfg.noise),
        "robot_visible": bool(cfg.robot_visible),
        **OmegaConf.to_container(cfg.env),
    }
    return EvalSetting(policy=cfg.policy.name, env=env, trials=cfg.trials,
                       seed_offset=cfg.seed_offset, checkpoint=cfg.checkpoint,
                       policy_params=OmegaConf.to_container(cfg.policy.params))


@hydra.main(version_base=None, config_path="conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    run_dir = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    summary = evaluate(setting_from_config(cfg), run_dir, workers=cfg.workers,
                       save_episodes=cfg.save_episodes, progress=cfg.progress)
    m = summary["metrics"]
    if m:
        log.info("%s: success %.2f, collision %.2f, timeout %.2f, time to goal %.2f s (%d eps)",
                 run_dir, m["success"]["mean"], m["collision"]["mean"], m["timeout"]["mean"],
                 m["time_to_goal"]["mean"] if m["time_to_goal"]["count"] else float("nan"),
                 summary["episodes"])


if __name__ == "__main__":
    main()
