"""The study's experiment configs through Hydra: their names, primary configs and test
blocks, composing them, expanding a sweep into its jobs exactly as the basic sweeper does,
and the callback that lets joblib workers spawn processes (every Hydra internal the study
uses is here)."""

from __future__ import annotations

import contextlib
import functools
import logging
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)


ROOT = Path(__file__).resolve().parents[3]
CONF_DIR = ROOT / "conf"
EXPERIMENT_DIR = CONF_DIR / "experiment"
#: The experiment that stands for the test blocks it lists in ``study.blocks``.
TEST_INDEX = "study_test"

def experiment_names() -> list[str]:
    """The study's experiments (``conf/experiment/study_*.yaml``)."""
    return sorted(p.stem for p in EXPERIMENT_DIR.glob("study_*.yaml"))


def primary_config(experiment: str) -> str:
    """The primary config an experiment extends: ``train`` or ``evaluate``."""
    names = experiment_names()
    if experiment not in names:
        raise ValueError(f"unknown experiment {experiment!r}; the study's experiments: {names}")
    return "train" if experiment.startswith("study_train") else "evaluate"


def script(experiment: str) -> Path:
    """The Hydra app an experiment runs with (``train.py`` / ``evaluate.py``)."""
    return ROOT / f"{primary_config(experiment)}.py"


def blocks(experiment: str, overrides: Sequence[str] = ()) -> list[str]:
    """The sweeps an experiment stands for: ``study.blocks`` of an index (study_test), or
    the experiment itself."""
    cfg = _compose(primary_config(experiment), [f"+experiment={experiment}",
                                                *_plain_overrides(overrides)])
    listed = OmegaConf.select(cfg, "study.blocks", default=None)
    if not listed or experiment != TEST_INDEX:  # the blocks inherit the list
        return [experiment]
    unknown = [b for b in listed if b not in experiment_names()]
    if unknown:
        raise ValueError(f"study.blocks names unknown experiments {unknown}")
    return list(listed)


def _parser():
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


def _plain_overrides(overrides: Sequence[str]) -> list[str]:
    """The overrides that are not sweeps (what ``compose`` accepts)."""
    parsed = _parser().parse_overrides(list(overrides))
    return [o.input_line for o in parsed if not o.is_sweep_override()]


@contextlib.contextmanager
def _hydra() -> Iterator[None]:
    """Hydra initialised on ``conf/`` (once: nested uses share it)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        yield
        return
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        yield


def _compose(config_name: str, overrides: Sequence[str]) -> DictConfig:
    """The composed config with ``hydra`` (cached: callers must not modify it)."""
    return _compose_cached(config_name, tuple(overrides))


@functools.lru_cache(maxsize=256)
def _compose_cached(config_name: str, overrides: tuple[str, ...]) -> DictConfig:
    from hydra import compose

    with _hydra():
        return compose(config_name=config_name, overrides=list(overrides),
                       return_hydra_config=True)


def expand(experiment: str, overrides: Sequence[str] = ()) -> list[list[str]]:
    """The jobs of one experiment's multirun: one override list per job, in the order and
    form Hydra's basic sweeper gives them (``hydra.sweeper.params``, then the overrides)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    head = [f"+experiment={experiment}", *overrides]
    cfg = _compose(primary_config(experiment), [head[0], *_plain_overrides(overrides)])
    params = OmegaConf.to_container(cfg.hydra.sweeper.params) or {}
    lines = [f"{k}={v}" for k, v in params.items()] + head
    return BasicSweeper.split_arguments(_parser().parse_overrides(lines), None)[0]


class SpawnableJobs(Callback):
    """Hydra callback (the study's experiments set it): lets a job start processes with the
    "spawn" method when it runs in a joblib (loky) worker.

    A loky worker's default start method is "loky", which a spawned child inherits as its
    own and cannot find ("cannot find context for 'loky'"): train.py's collector process
    and evaluate.py's worker pool would die. Outside loky workers nothing changes.
    """

    def on_job_start(self, config: Any = None, **kwargs: Any) -> None:
        import multiprocessing

        if multiprocessing.get_start_method(allow_none=True) == "loky":
            multiprocessing.set_start_method("spawn", force=True)
