"""The env's part of a run's identity: every EnvConfig field that changes results.

:func:`env_fields` flattens an :class:`~socialzoo.envs.EnvConfig` to ``env.<field>``
entries (taken with :func:`dataclasses.asdict`, so new env options join by themselves; a
learned crowd's checkpoint is named by its content hash) and :func:`env_defaults` gives
every field's default; :class:`socialzoo.utils.run_dirs.RunIdentity` holds them.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

from socialzoo.envs.config import EnvConfig
from socialzoo.utils.run_dirs import canonical, file_sha256

#: EnvConfig fields that do not change results (left out of identities).
ENV_NON_RESULT_FIELDS = ("render_mode",)


def env_fields(config: Any) -> dict[str, Any]:
    """Every field of an :class:`~socialzoo.envs.EnvConfig` that changes results, flat
    (``env.<field>``); a learned crowd's checkpoint is named by its content hash."""
    fields = {
        f"env.{k}": v
        for k, v in dataclasses.asdict(config).items()
        if k not in ENV_NON_RESULT_FIELDS
    }
    if fields.get("env.human_checkpoint"):
        fields["env.human_checkpoint"] = "sha256:" + file_sha256(fields["env.human_checkpoint"])
    return canonical(fields)


@functools.lru_cache(maxsize=1)
def env_defaults() -> dict[str, Any]:
    """``env.<field>``: the default of every EnvConfig field (see :attr:`RunIdentity.defaults`)."""
    out = {}
    for f in dataclasses.fields(EnvConfig):
        if f.default is not dataclasses.MISSING:
            out[f"env.{f.name}"] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            out[f"env.{f.name}"] = f.default_factory()
    return canonical(out)
