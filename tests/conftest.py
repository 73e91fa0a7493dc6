"""What the tests share: the repository root, benchmarks/env_hash.py as a module, and the
``slow`` marker (the few end-to-end runs that take most of the suite's time; CI runs them,
``pytest -m "not slow"`` leaves them out while working)."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: an end-to-end run of tens of seconds "
                                       "(deselect with -m 'not slow')")


def load_benchmark(name: str) -> ModuleType:
    """A script of benchmarks/ imported as a module (they are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def env_hash() -> ModuleType:
    """benchmarks/env_hash.py: the behaviour fingerprints and their host."""
    return load_benchmark("env_hash")
