"""What the batched torchrl envs share: B slots of one core, seeded ``seed + b``, each
restarted on its own when torchrl asks (``"_reset"``)."""

from __future__ import annotations

import numpy as np
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from socialzoo.envs.core import SocialNavCore


class CoreSlotsEnv(EnvBase):
    """A torchrl ``EnvBase`` over the slots of ``self.core`` (a
    :class:`~socialzoo.envs.core.SocialNavCore` with B = ``batch_size[0]``): slot b's first
    episode after :meth:`_set_seed` is seeded ``seed + b``, later ones continue its stream."""

    core: SocialNavCore
    _pending_seeds: list[int | None]

    def _set_seed(self, seed: int | None) -> None:
        base = 0 if seed is None else int(seed)
        self._pending_seeds = [base + b for b in range(self.batch_size[0])]

    def _reset_slots(self, tensordict: TensorDictBase | None) -> np.ndarray:
        """Restart the slots torchrl marks in ``"_reset"`` (all without it); [B] the mask."""
        b = self.batch_size[0]
        mask = np.ones(b, dtype=bool)
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(b).cpu().numpy().astype(bool)
        for index in np.flatnonzero(mask):
            self.core.reset(int(index), seed=self._pending_seeds[index])
            self._pending_seeds[index] = None
        return mask
