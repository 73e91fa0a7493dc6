"""The actor-critic learner's run: imitation warm start, then PPO on the same budget.

:class:`ActorCriticTrainer` trains ``policy=lstm_rl`` (the study's reading of LSTM-RL,
:mod:`socialzoo.rl.actor_critic`) into a run directory with the same files as the
value-based :class:`~socialzoo.rl.trainer.Trainer` (``checkpoints/{il,best,last}.pt``,
``episodes.csv``, ``validation.csv``, ``il.csv``, ``il_summary.json``, ``summary.json``,
TensorBoard), and the same schedule knobs where they apply:

1. **Imitation**: ``il.episodes`` demonstrator episodes (half of them in a second
   process), then ``il.epochs`` epochs of SGD on value MSE + policy cross-entropy over
   their last ``train.capacity`` transitions (what the value-based memory would hold).
2. **RL**: ``train.episodes`` on-policy episodes in batches of ``ac.episodes_per_batch``
   (collected with the current weights, then one PPO update); validation of the greedy
   policy on ``train.val_episodes`` episodes every ``train.val_interval`` episodes (at
   the first batch boundary at or after each multiple), ``best.pt`` by validation return,
   ``last.pt`` every ``train.checkpoint_interval`` episodes (at batch boundaries).

The value-based options (ε, target network, replay memory, look-ahead predictor,
collector process, policy lag) have no meaning here and are ignored. Everything is seeded
per episode, so ``resume=true`` continues from ``last.pt`` to the same numbers as an
uninterrupted run.
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import multiprocessing
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from socialzoo.networks.checkpoint import build_network, save_checkpoint
from socialzoo.networks.numerics import flush_denormals
from socialzoo.rl.actor_critic import ActorCriticLearner, imitation_data
from socialzoo.rl.episodes import EpisodeData, run_demonstrations
from socialzoo.rl.run_base import RunBase
from socialzoo.rl.run_log import RunLog, _write_csv
from socialzoo.rl.settings import TrainSettings
from socialzoo.utils.io import atomic_write_text


def _demonstrations(settings: TrainSettings, indices: list[int]) -> list[EpisodeData]:
    il = settings.il
    return run_demonstrations(settings.env, indices, settings.seed, il.safety_space,
                              il.slots, il.demonstrator)


class ActorCriticTrainer(RunBase):
    """One ``lstm_rl`` training run (see the module docstring)."""

    def __init__(self, settings: TrainSettings, run_dir: str | Path,
                 config: Mapping[str, Any] | None = None, progress: bool = True,
                 tensorboard: bool = True) -> None:
        super().__init__(settings, run_dir, config, progress, tensorboard,
                         ("il_collect", "il_train", "rl_collect", "rl_update", "validation"))
        self.network = build_network(settings.network_spec())
        self.learner = ActorCriticLearner(self.network, settings.env, settings.ac,
                                          seed=settings.seed, device=settings.device)
        self.next_validation = 0

    # -- checkpoints -----------------------------------------------------------------------

    def _payload(self, training: bool) -> dict:
        payload = self._checkpoint_payload()
        if training:
            payload["training"] = {"learner": self.learner.state_dict(),
                                   "best_return": self.best_return,
                                   "best_episode": self.best_episode,
                                   "next_validation": self.next_validation,
                                   "torch_rng": torch.get_rng_state(),
                                   "timings": dict(self.timings)}
        return payload

    def _restore(self, data: dict) -> None:
        tr = self._training_state(data)
        self.learner.load_state_dict(tr["learner"])
        self.episode = int(data["episode"])
        self.best_return = float(tr["best_return"])
        self.best_episode = tr["best_episode"]
        self.next_validation = int(tr["next_validation"])
        self.last_validation = data.get("validation")
        self.timings.update(tr.get("timings", {}))
        torch.set_rng_state(tr["torch_rng"])

    # -- phases ----------------------------------------------------------------------------

    def imitation(self) -> None:
        il = self.s.il
        t0 = time.perf_counter()
        indices = list(range(il.episodes))
        remote = indices[1::2]
        demos: list[EpisodeData] = []
        if remote:
            context = multiprocessing.get_context("spawn")
            with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as pool:
                future = pool.submit(_demonstrations, self.s, remote)
                demos = _demonstrations(self.s, indices[0::2]) + future.result()
        elif indices:
            demos = _demonstrations(self.s, indices)
        demos.sort(key=lambda d: d.index)
        self.timings["il_collect"] += time.perf_counter() - t0
        outcomes = [d.outcome for d in demos]
        t0 = time.perf_counter()
        rows: list[dict] = []
        if demos and il.epochs:
            # as the value-based memory: the last ``train.capacity`` transitions
            data = imitation_data(demos, self.s.env)[-self.s.train.capacity:]
            with flush_denormals():
                history = self.learner.imitation(data, il.epochs, il.lr, il.momentum,
                                                 il.batch_size)
            rows = [{"epoch": k, **h} for k, h in enumerate(history)]
        self.timings["il_train"] += time.perf_counter() - t0
        _write_csv(self.run_dir / "il.csv", ("epoch", "loss_value", "loss_policy"), rows)
        summary = {"episodes": len(demos),
                   **{o: outcomes.count(o) for o in ("success", "collision", "timeout")},
                   "epochs": rows[-1:] and rows[-1]}
        atomic_write_text(self.run_dir / "il_summary.json", json.dumps(summary, indent=2))

    def validate(self, log: RunLog) -> None:
        t0 = time.perf_counter()
        rollout = self.learner.collect(range(self.s.train.val_episodes), phase="val",
                                       greedy=True)
        self.timings["validation"] += time.perf_counter() - t0
        self._record_validation(self.episode, rollout.episodes, log,
                                lambda validation: self._payload(training=False))

    def _rl(self, log: RunLog) -> None:
        t, ac = self.s.train, self.s.ac
        end = t.episodes
        returns: deque = deque((float(r["return"]) for r in log.rows[-100:]), maxlen=100)
        successes: deque = deque((float(r["success"]) for r in log.rows[-100:]), maxlen=100)
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=end, initial=self.episode, desc=f"{self.s.policy} RL", unit="ep",
                       dynamic_ncols=True)
        wall0 = time.perf_counter()
        while self.episode < end:
            if t.val_episodes and self.episode >= self.next_validation:
                self.validate(log)
                self.next_validation = (self.episode // t.val_interval + 1) * t.val_interval
            k = self.episode
            block = list(range(k, min(k + ac.episodes_per_batch, end)))
            t0 = time.perf_counter()
            rollout = self.learner.collect(block)
            t1 = time.perf_counter()
            with flush_denormals():
                losses = self.learner.update(rollout) if rollout.data.shape[0] >= 2 else {}
            t2 = time.perf_counter()
            self.timings["rl_collect"] += t1 - t0
            self.timings["rl_update"] += t2 - t1
            loss = losses.get("loss_objective", math.nan) + losses.get("loss_critic", 0.0)
            self.episode = block[-1] + 1
            for ep in rollout.episodes:
                returns.append(ep["return"])
                successes.append(float(ep["outcome"] == "success"))
                log.episode({"episode": ep["index"], "outcome": ep["outcome"],
                             "success": int(ep["outcome"] == "success"),
                             "collision": int(ep["outcome"] == "collision"),
                             "timeout": int(ep["outcome"] == "timeout"),
                             "return": ep["return"], "steps": ep["steps"],
                             "time_to_goal": ep["time_to_goal"], "epsilon": math.nan,
                             "loss": loss, "memory": int(rollout.data.shape[0]),
                             "return_ma": float(np.mean(returns)),
                             "success_ma": float(np.mean(successes)),
                             "wall_s": round(time.perf_counter() - wall0, 3)})
            for key in ("entropy", "kl_approx", "clip_fraction", "loss_critic"):
                if key in losses:
                    log.scalar(f"train/{key}", losses[key], self.episode)
            if self.episode // t.checkpoint_interval != k // t.checkpoint_interval \
                    or self.episode == end:
                log.flush()
                save_checkpoint(self.last_path, self._payload(training=True))
            if bar is not None:
                bar.update(len(block))
                bar.set_postfix(ret=f"{np.mean(returns):.3f}", succ=f"{np.mean(successes):.2f}",
                                loss=f"{loss:.2e}", refresh=False)
        if bar is not None:
            bar.close()

    def _final_eval(self) -> dict:
        n = self.s.final_eval_episodes
        if not n:
            return {"episodes": 0}
        net, episode = self._best_network()
        tester = ActorCriticLearner(net, self.s.env, self.s.ac, seed=self.s.seed,
                                    device=self.s.device)
        rollout = tester.collect(range(n), phase="test", greedy=True)
        return self._final_summary(episode, rollout.episodes)

    def _train(self, resumed: bool) -> dict:
        last = self.last_path
        log = RunLog(self.run_dir, self.episode, self.tensorboard)
        try:
            if not resumed:
                if self.il_weights is not None:
                    self.network.load_state_dict(self.il_weights)
                else:
                    self.imitation()
                save_checkpoint(self.ckpt_dir / "il.pt", self._payload(training=False))
                save_checkpoint(last, self._payload(training=True))
            self._rl(log)
            if self.s.train.val_episodes and self.best_episode is None:
                self.validate(log)
            save_checkpoint(last, self._payload(training=True))
            self._ensure_best()
            return self._final_eval()
        finally:
            log.close()
