"""The environment's behaviour fingerprints equal the committed reference
(benchmarks/env_hash.py; a change that alters behaviour on purpose rewrites
tests/data/env_hashes.json in its own commit)."""

from __future__ import annotations

import json

import pytest


def test_fingerprints_equal_the_reference(env_hash):
    reference = json.loads(env_hash.REFERENCE.read_text())
    if not env_hash.same_host(reference.get("host"), env_hash.host()):
        pytest.skip(f"the reference was made on another kind of host ({reference.get('host')}); "
                    "compare with `benchmarks/env_hash.py --write` made here before a change")
    current = env_hash.fingerprints()
    assert env_hash.compare(current, reference["hashes"]) == []
    assert env_hash.total(current) == reference["total"]


def test_a_changed_behaviour_or_configuration_is_caught(env_hash):
    options = {"human_model": "sfm", "scenario": "cc", "n_humans": 2}
    base = env_hash.parallel_fingerprint(options)
    assert env_hash.parallel_fingerprint(options) == base  # deterministic
    pushed = env_hash.parallel_fingerprint({**options, "human_model_params": {"A": 2.1}})
    assert pushed != base
    assert env_hash.compare({"a": base, "b": "x"}, {"a": pushed, "c": "y"}) == ["a", "b", "c"]


def test_hosts_compare_by_architecture_and_numpy_cpu_features(env_hash):
    here = env_hash.host()
    assert env_hash.same_host(here, {**here, "llvm_cpu": "other", "numba": "0"})
    assert not env_hash.same_host(here, {**here, "numpy_cpu_features": ["SSE"]})
    assert not env_hash.same_host(here, {**here, "machine": "aarch64"})
    assert not env_hash.same_host(here, None)
