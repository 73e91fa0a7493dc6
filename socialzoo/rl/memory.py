"""The experience memory: a torchrl ``ReplayBuffer`` of joint states and value targets.

Like the reference's ``ReplayMemory`` it is a ring of ``capacity`` (100,000) entries that
overwrites the oldest ones. Each entry is one visited state s_t ([N, 13] joint state) and,
with the reference's ``targets="at_insert"``, its value target y_t fixed when the episode
enters memory (``"value"``); with ``targets="at_sample"`` the entry keeps the transition
(``"reward"`` r_t, ``"next_state"`` s_{t+1}, ``"terminal"``) and the target is
recomputed with the current target network for every batch.

Batches are drawn uniformly with replacement from the whole memory by a dedicated
``torch.Generator`` (saved in checkpoints); all the batches of one learning episode are
drawn at once (nothing enters memory during them, so this is the same distribution as
drawing them one by one) and gathered from the storage in one call.

The storage lives on ``device`` (the learner's); the sampling generator stays on the CPU,
so the batches drawn are the same on every device.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import LazyTensorStorage, RandomSampler, ReplayBuffer

TARGET_MODES = ("at_insert", "at_sample")


class ValueMemory:
    """Ring memory over a torchrl ``ReplayBuffer`` (``LazyTensorStorage``)."""

    def __init__(self, capacity: int = 100_000, targets: str = "at_insert",
                 generator: torch.Generator | None = None,
                 device: str | torch.device = "cpu") -> None:
        if targets not in TARGET_MODES:
            raise ValueError(f"targets must be one of {TARGET_MODES}, got {targets!r}")
        if capacity < 1:
            raise ValueError(f"memory capacity must be >= 1, got {capacity!r}")
        self.capacity = int(capacity)
        self.targets = targets
        self.generator = generator if generator is not None else torch.Generator()
        self.device = torch.device(device)
        self.buffer = self._new_buffer()

    def _new_buffer(self) -> ReplayBuffer:
        return ReplayBuffer(storage=LazyTensorStorage(self.capacity, device=self.device),
                            sampler=RandomSampler())

    def __len__(self) -> int:
        return len(self.buffer)

    def extend(self, data: TensorDict) -> None:
        """Append entries (a TensorDict with batch size [T]) in order."""
        if data.batch_size[0] > 0:
            if self.device.type != "cpu":
                data = data.to(self.device)
            self.buffer.extend(data)

    def sample(self, n_batches: int, batch_size: int) -> TensorDict:
        """``n_batches`` batches of ``batch_size`` entries: batch size [n_batches, batch_size]."""
        if len(self) == 0:
            raise RuntimeError("the memory is empty: no episode has entered it yet")
        index = torch.randint(len(self), (n_batches * batch_size,), generator=self.generator)
        return self.gather(index).reshape(n_batches, batch_size)

    def gather(self, index: torch.Tensor) -> TensorDict:
        """The entries at ``index`` (one ``index_select`` per field of the storage; the
        storage's generic ``get`` does the same in about three times the time)."""
        storage = getattr(self.buffer.storage, "_storage", None)
        if self.device.type != "cpu":
            index = index.to(self.device)
        if isinstance(storage, TensorDictBase) and storage.batch_size[0] >= len(self):
            return TensorDict({k: v.index_select(0, index)
                               for k, v in storage.items(include_nested=True, leaves_only=True)},
                              batch_size=[index.shape[0]])
        return self.buffer.storage.get(index)

    def epoch(self, batch_size: int) -> list[TensorDict]:
        """One pass over the whole memory in a random order (the IL epochs)."""
        order = torch.randperm(len(self), generator=self.generator)
        data = self.gather(order)
        return [data[i:i + batch_size] for i in range(0, len(self), batch_size)]

    # -- checkpoints -------------------------------------------------------------------------

    def state_dict(self) -> dict:
        n = len(self)
        data = self.buffer.storage.get(torch.arange(n, device=self.device)) if n else None
        if data is not None and self.device.type != "cpu":
            data = data.cpu()  # checkpoints hold CPU tensors: they load on any machine
        writer = self.buffer._writer.state_dict()
        return {"capacity": self.capacity, "targets": self.targets, "length": n,
                "data": None if data is None else data.to_dict(),
                "cursor": int(writer["_cursor"]), "write_count": int(writer["_write_count"]),
                "generator": self.generator.get_state()}

    def load_state_dict(self, state: dict) -> None:
        if state["capacity"] != self.capacity or state["targets"] != self.targets:
            raise ValueError(f"memory checkpoint has capacity {state['capacity']} / targets "
                             f"{state['targets']!r}, this run {self.capacity} / {self.targets!r}")
        self.buffer = self._new_buffer()
        if state["length"]:
            data = TensorDict(state["data"], batch_size=[state["length"]])
            self.buffer.extend(data)
        self.buffer._writer.load_state_dict({"_cursor": state["cursor"],
                                             "_write_count": state["write_count"]})
        self.generator.set_state(state["generator"])
