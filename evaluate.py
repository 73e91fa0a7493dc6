"""Evaluate a robot policy on the study's test protocol (Hydra).

    python evaluate.py policy=ssp scenario=pt human_model=sfm n_humans=15
    python evaluate.py --multirun policy=bp,ssp,orca scenario=cc,pt \
        human_model=orca,sfm,hsfm n_humans=5,10,15,20,25

Writes ``episodes.csv``, ``summary.json``, ``identity.json`` and the resolved
``config.yaml`` into the run directory (``hydra.run.dir`` / ``hydra.sweep.dir``; the
default name ends with a short hash of the options it does not spell). Re-running the same
command resumes, running only the trials that are missing; a directory holding another
setting, or in use by another process, is refused (socialzoo.run_identity).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from socialzoo.experiments.evaluation import evaluate, setting_from_config

log = logging.getLogger(__name__)

__all__ = ["main", "setting_from_config"]


@hydra.main(version_base=None, config_path="conf", config_name="evaluate")
def main(cfg: DictConfig) -> None:
    run_dir = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    summary = evaluate(setting_from_config(cfg), run_dir, workers=cfg.workers,
                       save_episodes=cfg.save_episodes, progress=cfg.progress,
                       config=OmegaConf.to_container(cfg, resolve=True),
                       device=cfg.get("device", "cpu"), batch_size=cfg.batch_size)
    m = summary["metrics"]
    if m:
        log.info("%s: success %.2f, collision %.2f, timeout %.2f, time to goal %.2f s (%d eps)",
                 run_dir, m["success"]["mean"], m["collision"]["mean"], m["timeout"]["mean"],
                 m["time_to_goal"]["mean"] if m["time_to_goal"]["count"] else float("nan"),
                 summary["episodes"])


if __name__ == "__main__":
    main()
