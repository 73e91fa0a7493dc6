"""Value-based learning (CrowdNav lineage) with torchrl: CADRL and SARL.

* :mod:`~socialzoo.policies.lookahead` — one-step look-ahead over the 81 actions, one forward
  pass for all actions × humans; human prediction by the crowd's model or constant
  velocity; ε-greedy; the torchrl actor module.
* :mod:`~socialzoo.rl.episodes` — training / validation episodes, the imitation
  demonstrators, per-episode seeding.
* :mod:`~socialzoo.rl.collector` — the torchrl collector of whole episodes, in process or
  in a worker process (collection overlapped with the updates).
* :mod:`~socialzoo.rl.memory` — the replay memory (torchrl ``ReplayBuffer``, 100,000).
* :mod:`~socialzoo.rl.loss` — the value loss (torchrl ``LossModule``), value targets.
* :mod:`~socialzoo.rl.optim` — momentum SGD over one flat parameter buffer.
* :mod:`~socialzoo.networks.checkpoint` — the versioned checkpoint format.
* :mod:`~socialzoo.rl.trainer` — imitation learning, the RL schedule, logging, resume
  (what ``train.py`` runs).
"""

from socialzoo.rl.settings import ILSettings, RLSettings, TrainSettings, epsilon_at
from socialzoo.rl.trainer import Trainer

__all__ = ["ILSettings", "RLSettings", "TrainSettings", "Trainer", "epsilon_at"]
