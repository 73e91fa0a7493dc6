"""Train a robot policy (CADRL, SARL, LSTM-RL) on the reference schedule (Hydra).

    python train.py                                          # SARL, HS, HSFM, 10,000 episodes
    python train.py policy=cadrl human_model=sfm scenario=cc
    python train.py policy=lstm_rl            # actor-critic LSTM-RL (PPO, socialzoo.rl.ac_trainer)
    python train.py policy=lstm_rl_value      # value-based LSTM-RL (the reference's software)
    python train.py --multirun policy=cadrl,sarl human_model=sfm,hsfm scenario=cc,pt,hs
    python train.py resume=true                              # continue the run in its dir
    python train.py +experiment=learned_humans               # a learned crowd (MAPPO)

Writes into the run directory (``hydra.run.dir``, default
``runs/train/<policy>_<scenario>_<model>_n<humans>_s<seed>_<hash>``, the hash of every other
option that changes results): ``identity.json`` (what the directory holds),
``config.yaml`` (resolved), ``checkpoints/last.pt`` and ``checkpoints/best.pt`` (for
``evaluate.py checkpoint=``), ``episodes.csv``, ``validation.csv``, ``il.csv``,
``il_summary.json``, ``tensorboard/`` and ``summary.json`` (final evaluation and timings).
A directory holding a run is only resumed (``resume=true``, same setting, naming each
differing option otherwise), never overwritten, and one process at a time writes it.
Long runs belong in the background: ``nohup python train.py ... > runs/train.log 2>&1 &``;
``resume=true`` picks them up.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from socialzoo.envs.config import strict_bool
from socialzoo.rl.ac_trainer import ActorCriticTrainer
from socialzoo.rl.trainer import ACTOR_CRITIC, Trainer, settings_from_config

log = logging.getLogger(__name__)

__all__ = ["main", "settings_from_config"]


@hydra.main(version_base=None, config_path="conf", config_name="train")
def main(cfg: DictConfig) -> None:
    run_dir = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    for name in ("resume", "progress", "tensorboard"):
        strict_bool(name, cfg.get(name, False))
    if cfg.get("mappo") is not None:  # +experiment=learned_humans: socialzoo.rl.human_trainer
        from socialzoo.rl.human_trainer import train_from_config

        summary = train_from_config(cfg, run_dir)
        log.info("%s: learned crowd, %d iterations; final evaluation %s", run_dir,
                 summary["iterations"], summary["final_evaluation"])
        return
    settings = settings_from_config(cfg)
    settings.validate()
    resolved = OmegaConf.to_container(cfg, resolve=True)
    trainer_cls = ActorCriticTrainer if settings.policy in ACTOR_CRITIC else Trainer
    trainer = trainer_cls(settings, run_dir, config=resolved,
                          progress=strict_bool("progress", cfg.progress),
                          tensorboard=strict_bool("tensorboard", cfg.tensorboard))
    summary = trainer.run(resume=strict_bool("resume", cfg.resume),
                          config_yaml=OmegaConf.to_yaml(cfg, resolve=True))
    final = summary["final_evaluation"]
    log.info("%s: %d episodes; best validation return %s (episode %s); final evaluation "
             "success %.2f over %d episodes", run_dir, summary["episodes"],
             summary["best_validation_return"], summary["best_episode"],
             final.get("success", float("nan")), final.get("episodes", 0))


if __name__ == "__main__":
    main()
