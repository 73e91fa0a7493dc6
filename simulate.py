"""Simulate a scenario's crowd (no robot) and save its trajectory and figure.

    python simulate.py                                   # CC, HSFM, 5 humans, 30 s
    python simulate.py scenario=pt human_model=sfm n_humans=10 seed=3
    python simulate.py --multirun human_model=sfm,hsfm,hsfm_original

Writes ``trajectory.npz``, ``trajectory.png`` and the resolved ``config.yaml`` into the
run directory (``hydra.run.dir``, default ``outputs/simulate/<setting>``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf

from socialzoo.crowd import simulate_crowd
from socialzoo.utils.io import atomic_write_text, save_npz_atomic

log = logging.getLogger(__name__)


@hydra.main(version_base=None, config_path="conf", config_name="simulate")
def main(cfg: DictConfig) -> None:
    run_dir = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    out = simulate_crowd(
        scenario=cfg.scenario.name,
        human_model=cfg.human_model.name,
        n_humans=cfg.n_humans,
        duration=cfg.duration,
        seed=cfg.seed,
        dt=cfg.dt,
        robot_step=cfg.robot_step,
        scenario_params=OmegaConf.to_container(cfg.scenario.params),
        model_params=OmegaConf.to_container(cfg.human_model.params),
    )
    arrays = {k: v for k, v in out.items() if isinstance(v, np.ndarray)}
    save_npz_atomic(run_dir / "trajectory.npz", **arrays)
    if cfg.figure:
        from socialzoo.render import save_crowd_figure

        save_crowd_figure(out, run_dir / "trajectory.png",
                          title=f"{cfg.scenario.name.upper()} / {cfg.human_model.name}, "
                                f"{cfg.n_humans} humans, seed {cfg.seed}")
    log.info("wrote %s", run_dir)


if __name__ == "__main__":
    main()
