"""The value-based learner: imitation warm start, then the reference's RL schedule.

:class:`Trainer` runs one training run into a run directory (what ``train.py`` calls):

1. **Imitation learning** (``il``): ``il.episodes`` demonstrator episodes (the robot moved
   by the crowd's own model, :mod:`socialzoo.rl.episodes`) enter memory with discounted
   Monte-Carlo value targets; then ``il.epochs`` passes over the memory, SGD (momentum
   0.9) at ``il.lr``; the result is ``checkpoints/il.pt``. ``il.checkpoint=PATH`` starts
   from such weights instead (with an empty memory, as the reference reusing its
   ``il_model.pth``).
2. **RL**: for every episode k: ε_k (0.5 -> 0.1 linearly over 4,000 episodes), validation
   of the current network every ``val_interval`` episodes (before collecting episode k,
   as the reference), one ε-greedy look-ahead episode (only successes and collisions
   enter memory, with targets per ``targets``), ``batches_per_episode`` batches of
   ``batch_size`` (a fresh SGD at ``train.lr``), the target network refreshed every
   ``target_update_interval`` episodes, ``last.pt`` every ``checkpoint_interval``
   episodes, ``best.pt`` at the best validation return.

With ``collector="process"`` and ``policy_lag=1`` episode k + 1 is collected in a worker
process, with the weights from before the updates of episode k, while those updates run
here (a one-episode policy lag; everything else — the updates per episode, the moment
targets are computed, the target-network and ε schedules — is unchanged). ``policy_lag=0``
is the reference order. Either way the run is a function of its options and seed: every
episode has its own seed, the memory samples from its own generator, and ``resume=true``
continues from ``last.pt`` to the same numbers as an uninterrupted run.
"""

from __future__ import annotations

import functools
import json
import math
import time
import warnings
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from socialzoo.networks.checkpoint import build_network, save_checkpoint
from socialzoo.networks.numerics import flush_denormals
from socialzoo.rl.collector import CollectorSpec, InlineCollector, ProcessCollector, flat_weights
from socialzoo.rl.episodes import EpisodeData, discounted_returns, episode_seed
from socialzoo.rl.loss import ValueLoss
from socialzoo.rl.memory import ValueMemory
from socialzoo.rl.optim import FlatSGD
from socialzoo.rl.run_base import RunBase
from socialzoo.rl.run_log import RunLog, _write_csv
from socialzoo.rl.settings import (  # noqa: F401  (re-exported: train.py's and the tests' names)
    ACTOR_CRITIC,
    TRAINABLE,
    ILSettings,
    RLSettings,
    TrainSettings,
    adoption_identity,
    epsilon_at,
    settings_from_config,
)
from socialzoo.utils.devices import cpu_copy, resolve_device
from socialzoo.utils.io import atomic_write_text


class Trainer(RunBase):
    """One training run (see the module docstring)."""

    def __init__(self, settings: TrainSettings, run_dir: str | Path,
                 config: Mapping[str, Any] | None = None, progress: bool = True,
                 tensorboard: bool = True) -> None:
        super().__init__(settings, run_dir, config, progress, tensorboard,
                         ("il_collect", "il_train", "rl_wait", "rl_update", "rl_other"))
        self.device = resolve_device(settings.device)
        self.network = build_network(settings.network_spec()).to(self.device)
        if settings.train.precision != "float32":
            warnings.warn(f"train.precision={settings.train.precision!r}: on SARL-HS-HSFM "
                          "this learned less than float32 (docs/performance.md, \"Training "
                          "in bfloat16\"); the study trains in float32", stacklevel=2)
        self.loss = ValueLoss(self.network, settings.env.discount, settings.train.targets,
                              settings.train.precision)
        self.memory = ValueMemory(settings.train.capacity, settings.train.targets,
                                  torch.Generator().manual_seed(settings.seed), self.device)
        self.optimizer: FlatSGD | None = None
        self.inflight: dict | None = None
        self.pending_val: dict[int, torch.Tensor] = {}
        t = settings.train
        self.val_seeds = [episode_seed(settings.seed, "val", k) for k in range(t.val_episodes)]
        self.test_seeds = [episode_seed(settings.seed, "test", k)
                           for k in range(settings.final_eval_episodes)]

    # -- helpers ---------------------------------------------------------------------------

    def epsilon(self, episode: int) -> float:
        t = self.s.train
        return epsilon_at(episode, t.epsilon_start, t.epsilon_end, t.epsilon_decay)

    def _spec(self) -> CollectorSpec:
        return CollectorSpec(config=self.s.env,
                             network_factory=functools.partial(build_network,
                                                               self.s.network_spec()),
                             seed=self.s.seed, predictor=self.s.train.predictor,
                             demo_slots=self.s.il.slots, safety_space=self.s.il.safety_space,
                             demonstrator=self.s.il.demonstrator, threads=1)

    def _entries(self, ep: EpisodeData, values: torch.Tensor) -> TensorDict:
        t = ep.steps
        data = {"state": ep.states, "value": values}
        if self.s.train.targets == "at_sample":
            nxt = torch.cat([ep.states[1:], ep.states[-1:]])
            terminal = torch.zeros(t, 1, dtype=torch.bool)
            terminal[-1] = True
            data.update(reward=torch.as_tensor(ep.rewards, dtype=torch.float32).unsqueeze(-1),
                        next_state=nxt, terminal=terminal)
        return TensorDict(data, batch_size=[t])

    def _payload(self, training: bool) -> dict:
        payload = self._checkpoint_payload()
        if training:
            payload["training"] = {
                "optimizer": self.optimizer.state_dict() if self.optimizer else None,
                "target_weights": cpu_copy(self.loss.target_state_dict()),
                "memory": self.memory.state_dict(),
                "inflight": self.inflight,
                "pending_validations": {int(k): v for k, v in self.pending_val.items()},
                "best_return": self.best_return, "best_episode": self.best_episode,
                "torch_rng": torch.get_rng_state(),
                "timings": dict(self.timings),
            }
        return payload

    def save_last(self) -> None:
        save_checkpoint(self.last_path, self._payload(training=True))

    def _restore(self, data: dict) -> None:
        tr = self._training_state(data)
        self.network.load_state_dict(data["weights"])
        self.loss.load_target_state_dict(tr["target_weights"])
        self.memory.load_state_dict(tr["memory"])
        self.optimizer = FlatSGD(self.network, self.s.train.lr, self.s.train.momentum)
        if tr["optimizer"] is not None:
            self.optimizer.load_state_dict(tr["optimizer"])
        self.episode = int(data["episode"])
        self.inflight = tr["inflight"]
        self.pending_val = dict(tr["pending_validations"])
        self.best_return = float(tr["best_return"])
        self.best_episode = tr["best_episode"]
        self.last_validation = data.get("validation")
        self.timings.update(tr.get("timings", {}))
        torch.set_rng_state(tr["torch_rng"])

    # -- phases ----------------------------------------------------------------------------

    def _push(self, ep: EpisodeData, values: torch.Tensor) -> None:
        if ep.enters_memory:
            self.memory.extend(self._entries(ep, values))

    def imitation(self, collector) -> None:
        il = self.s.il
        t0 = time.perf_counter()
        indices = list(range(il.episodes))
        split = isinstance(collector, ProcessCollector)
        remote = indices[1::2] if split else []
        local = indices[0::2] if split else indices
        if remote:
            collector.request_demonstrations(remote)
        spec = self._spec()
        from socialzoo.rl.episodes import run_demonstrations

        demos = run_demonstrations(spec.config, local, spec.seed, spec.safety_space,
                                   spec.demo_slots, spec.demonstrator)
        if remote:
            demos += collector.demonstrations()
        demos.sort(key=lambda d: d.index)
        discount = self.s.env.discount
        for ep in demos:
            values = torch.as_tensor(discounted_returns(ep.rewards, discount),
                                     dtype=torch.float32).unsqueeze(-1)
            self._push(ep, values)
        self.timings["il_collect"] += time.perf_counter() - t0
        outcomes = [d.outcome for d in demos]
        il_summary = {"episodes": len(demos),
                      **{o: outcomes.count(o) for o in ("success", "collision", "timeout")},
                      "memory": len(self.memory)}
        t0 = time.perf_counter()
        rows = []
        if len(self.memory) and il.epochs:
            opt = FlatSGD(self.network, il.lr, il.momentum)
            bar = self._bar(il.epochs, "IL epochs", 0)
            for epoch in range(il.epochs):
                losses = []
                with flush_denormals():
                    for batch in self.memory.epoch(il.batch_size):
                        opt.zero_grad()
                        losses.append(self.loss.loss_and_grad(batch["state"], batch["value"]))
                        opt.step()
                mean = float(torch.stack(losses).mean())
                rows.append({"epoch": epoch, "loss": mean})
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(loss=f"{mean:.4g}")
            if bar is not None:
                bar.close()
        self.timings["il_train"] += time.perf_counter() - t0
        _write_csv(self.run_dir / "il.csv", ("epoch", "loss"), rows)
        atomic_write_text(self.run_dir / "il_summary.json",
                          json.dumps({**il_summary, "epochs": rows[-1:] and rows[-1]}, indent=2))
        self.loss.update_target()

    def _updates(self) -> float:
        t = self.s.train
        if len(self.memory) == 0:
            return math.nan
        data = self.memory.sample(t.batches_per_episode, t.batch_size)
        states = data["state"]
        total = torch.zeros((), dtype=torch.float64, device=self.device)
        opt, loss_fn = self.optimizer, self.loss
        if t.targets == "at_insert":
            values = data["value"]
            for i in range(t.batches_per_episode):
                opt.zero_grad()
                total += loss_fn.loss_and_grad(states[i], values[i])
                opt.step()
        else:
            reward, nxt, terminal = data["reward"], data["next_state"], data["terminal"]
            for i in range(t.batches_per_episode):
                target = loss_fn.batch_targets(reward[i], nxt[i], terminal[i])
                opt.zero_grad()
                total += loss_fn.loss_and_grad(states[i], target)
                opt.step()
        return float(total) / t.batches_per_episode

    def _bar(self, total: int, desc: str, initial: int):
        if not self.progress:
            return None
        from tqdm import tqdm

        return tqdm(total=total, initial=initial, desc=desc, unit="ep", dynamic_ncols=True)

    def _handle_validations(self, collector, log: RunLog, wait: bool = False) -> None:
        if not self.pending_val:
            return
        for tag, rows in collector.finished_validations(wait=wait):
            weights = self.pending_val.pop(tag)

            def best_payload(validation: dict, weights=weights, tag=tag) -> dict:
                net = build_network(self.s.network_spec())
                torch.nn.utils.vector_to_parameters(weights, net.parameters())
                return {**self._payload(training=False), "weights": net.state_dict(),
                        "episode": tag, "validation": validation}

            self._record_validation(tag, rows, log, best_payload)

    def _train(self, resumed: bool) -> dict:
        spec = self._spec()
        collector = ProcessCollector(spec) if self.s.train.collector == "process" \
            else InlineCollector(spec)
        log = RunLog(self.run_dir, self.episode, self.tensorboard)
        try:
            if not resumed:
                if self.il_weights is not None:  # the reference reuses il_model.pth this way
                    self.network.load_state_dict(self.il_weights)
                    self.loss.update_target()
                else:
                    self.imitation(collector)
                save_checkpoint(self.ckpt_dir / "il.pt", self._payload(training=False))
                self.optimizer = FlatSGD(self.network, self.s.train.lr, self.s.train.momentum)
                self.save_last()
            self._rl(collector, log)
            while self.pending_val:
                self._handle_validations(collector, log, wait=True)
            self.save_last()
            self._ensure_best()
            return self._final_eval(collector)
        finally:
            log.close()
            collector.close()

    def _final_eval(self, collector) -> dict:
        if not self.test_seeds:
            return {"episodes": 0}
        net, episode = self._best_network()
        collector.request_validation(-1, flat_weights(net), self.test_seeds)
        rows = []
        while not rows:
            for tag, r in collector.finished_validations(wait=True):
                if tag == -1:
                    rows = r
        return self._final_summary(episode, rows)

    def _rl(self, collector, log: RunLog) -> None:
        t = self.s.train
        end = t.episodes
        lag = t.policy_lag
        returns: deque = deque(maxlen=100)
        successes: deque = deque(maxlen=100)
        for row in log.rows[-100:]:
            returns.append(float(row["return"]))
            successes.append(float(row["success"]))
        for tag, weights in sorted(self.pending_val.items()):
            collector.request_validation(tag, weights, self.val_seeds)
        if self.episode < end and lag:
            if self.inflight is not None and self.inflight["index"] == self.episode:
                weights = self.inflight["weights"]
            else:
                weights = flat_weights(self.network)
            collector.request_episode(self.episode, self.epsilon(self.episode), weights)
        bar = self._bar(end, f"{self.s.policy} RL", self.episode)
        wall0 = time.perf_counter()
        while self.episode < end:
            k = self.episode
            t0 = time.perf_counter()
            if t.val_episodes and k % t.val_interval == 0:
                weights = flat_weights(self.network)
                self.pending_val[k] = weights
                collector.request_validation(k, weights, self.val_seeds)
            if not lag:
                collector.request_episode(k, self.epsilon(k), flat_weights(self.network))
            ep = collector.episode(k)
            t1 = time.perf_counter()
            with flush_denormals():
                values = self.loss.episode_targets(ep.states, ep.rewards) \
                    if ep.enters_memory else None
            self._push(ep, values)
            self.inflight = None
            if lag:  # episode k + 1 is collected with the weights from before these updates
                weights = flat_weights(self.network)
                self.inflight = {"index": k + 1, "weights": weights}
                if k + 1 < end:
                    collector.request_episode(k + 1, self.epsilon(k + 1), weights)
            t2 = time.perf_counter()
            with flush_denormals():
                loss = self._updates()
            t3 = time.perf_counter()
            self.episode = k + 1
            if self.episode % t.target_update_interval == 0:
                self.loss.update_target()
            summary = ep.summary()
            returns.append(summary["return"])
            successes.append(float(summary["outcome"] == "success"))
            row = {"episode": k, "outcome": summary["outcome"],
                   "success": int(summary["outcome"] == "success"),
                   "collision": int(summary["outcome"] == "collision"),
                   "timeout": int(summary["outcome"] == "timeout"),
                   "return": summary["return"], "steps": summary["steps"],
                   "time_to_goal": summary["time_to_goal"], "epsilon": self.epsilon(k),
                   "loss": loss, "memory": len(self.memory),
                   "return_ma": float(np.mean(returns)), "success_ma": float(np.mean(successes)),
                   "wall_s": round(time.perf_counter() - wall0, 3)}
            log.episode(row)
            self._handle_validations(collector, log)
            if self.episode % t.checkpoint_interval == 0 or self.episode == end:
                log.flush()
                self.save_last()
            t4 = time.perf_counter()
            self.timings["rl_wait"] += t1 - t0
            self.timings["rl_update"] += t3 - t2
            self.timings["rl_other"] += (t2 - t1) + (t4 - t3)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(ret=f"{row['return_ma']:.3f}", succ=f"{row['success_ma']:.2f}",
                                eps=f"{row['epsilon']:.3f}", loss=f"{loss:.2e}", refresh=False)
        if bar is not None:
            bar.close()
