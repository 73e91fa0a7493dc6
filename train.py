"""Train a robot policy (CADRL, SARL, LSTM-RL) on the reference schedule (Hydra).

    python train.py                                          # SARL, HS, HSFM, 10,000 episodes
    python train.py policy=cadrl human_model=sfm scenario=cc
    python train.py policy=lstm_rl            # actor-critic LSTM-RL (PPO, socialzoo.rl.ac_trainer)
    python train.py policy=lstm_rl_value      # value-based LSTM-RL (the reference's software)
    python train.py --multirun policy=cadrl,sarl human_model=sfm,hsfm scenario=cc,pt,hs
    python train.py resume=true                              # continue the run in its dir
    python train.py +experiment=learned_humans               # a learned crowd (MAPPO)

Writes into the run directory (``hydra.run.dir``, default
``runs/train/<policy>_<scenario>_<model>_n<humans>_s<seed>``): ``config.yaml`` (resolved),
``checkpoints/last.pt`` and ``checkpoints/best.pt`` (for ``evaluate.py checkpoint=``),
``episodes.csv``, ``validation.csv``, ``il.csv``, ``il_summary.json``, ``tensorboard/`` and
``summary.json`` (final evaluation and timings). Long runs belong in the background:
``nohup python train.py ... > runs/train.log 2>&1 &``; ``resume=true`` picks them up.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from socialzoo.envs.config import EnvConfig
from socialzoo.io import atomic_write_text
from socialzoo.rl.ac_trainer import ActorCriticTrainer
from socialzoo.rl.actor_critic import ActorCriticSettings
from socialzoo.rl.trainer import (
    ACTOR_CRITIC,
    TRAINABLE,
    ILSettings,
    RLSettings,
    Trainer,
    TrainSettings,
)

log = logging.getLogger(__name__)


def settings_from_config(cfg: DictConfig) -> TrainSettings:
    """TrainSettings of a resolved train config; ValueError naming a bad option."""
    policy = cfg.policy.name
    if policy not in TRAINABLE:
        raise ValueError(f"policy {policy!r} is not trainable by train.py; trainable "
                         f"policies: {list(TRAINABLE)}")
    env_options = OmegaConf.to_container(cfg.env, resolve=True)
    env = EnvConfig.from_kwargs(**{  # env options (e.g. a per-human env.human_model) win
        "scenario": cfg.scenario.name,
        "scenario_params": OmegaConf.to_container(cfg.scenario.params, resolve=True),
        "human_model": cfg.human_model.name,
        "human_model_params": OmegaConf.to_container(cfg.human_model.params, resolve=True),
        "n_humans": cfg.n_humans, **env_options})
    sections = {}
    for name, cls in (("il", ILSettings), ("train", RLSettings), ("ac", ActorCriticSettings)):
        options = OmegaConf.to_container(cfg.get(name, {}), resolve=True)
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown {name} option(s) {unknown}; valid: {sorted(known)}")
        sections[name] = cls(**options)
    return TrainSettings(policy=policy,
                         network=OmegaConf.to_container(cfg.policy.network, resolve=True),
                         env=env, seed=int(cfg.seed), il=sections["il"],
                         train=sections["train"], ac=sections["ac"],
                         final_eval_episodes=int(cfg.final_eval_episodes),
                         max_training_humans=cfg.policy.get("max_training_humans"))


@hydra.main(version_base=None, config_path="conf", config_name="train")
def main(cfg: DictConfig) -> None:
    run_dir = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    if cfg.get("mappo") is not None:  # +experiment=learned_humans: socialzoo.rl.human_trainer
        from socialzoo.rl.human_trainer import train_from_config

        run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
        summary = train_from_config(cfg, run_dir)
        log.info("%s: learned crowd, %d iterations; final evaluation %s", run_dir,
                 summary["iterations"], summary["final_evaluation"])
        return
    settings = settings_from_config(cfg)
    settings.validate()
    run_dir.mkdir(parents=True, exist_ok=True)
    resolved = OmegaConf.to_container(cfg, resolve=True)
    atomic_write_text(run_dir / "config.yaml", OmegaConf.to_yaml(cfg, resolve=True))
    trainer_cls = ActorCriticTrainer if settings.policy in ACTOR_CRITIC else Trainer
    trainer = trainer_cls(settings, run_dir, config=resolved, progress=bool(cfg.progress),
                          tensorboard=bool(cfg.tensorboard))
    summary = trainer.run(resume=bool(cfg.resume))
    final = summary["final_evaluation"]
    log.info("%s: %d episodes; best validation return %s (episode %s); final evaluation "
             "success %.2f over %d episodes", run_dir, summary["episodes"],
             summary["best_validation_return"], summary["best_episode"],
             final.get("success", float("nan")), final.get("episodes", 0))


if __name__ == "__main__":
    main()
