"""What a run directory holds: its identity record, the check before resuming, its lock.

(The env's part of an identity, every EnvConfig field, is :mod:`socialzoo.envs.identity`.)

Every run directory (``evaluate.py``, ``train.py``, the learned-crowd trainer) holds
``identity.json``, written before any result::

    {
      "format": "socialzoo.run_identity", "format_version": 1,
      "kind": "evaluate" | "train" | "learned_humans",
      "fields": {"env.n_humans": 5, "policy": "sarl", "checkpoint_sha256": "...", ...},
      "hash": "3f9c0a...",          # sha256 of kind + fields (canonical JSON), 16 hex digits
      "extent": {"trials": 100},    # how far the run goes: may grow when it is resumed
      "code_version": "socialzoo 0.1.0 (git d68e6aa)",   # recorded, never matched
    }

``fields`` is everything that changes the results: every :class:`~socialzoo.envs.EnvConfig`
field (taken with :func:`dataclasses.asdict`, so new env options join by themselves), the
policy and its parameters, the content hash (sha256) of every checkpoint the run reads,
the seed offset, and for training the schedule and the seed. Options that do not change
results (workers, lockstep batch sizes, threads, progress bars, devices, paths of files
whose content is hashed) are left out. ``extent`` holds the trial / episode / iteration
count and the size of a trainer's final evaluation (redone on every resume): a run extended
to more of them is the same run.

:func:`open_run` is what every run does first: take the directory's exclusive lock
(:func:`run_lock`: a second writer fails naming the holder's PID), compare the stored
identity with the requested one (a resume proceeds only when the fields match; otherwise
:class:`RunMismatch` names each differing field and how to start fresh), and write the
record. Directories written before identity records existed are checked field by field
against their ``config.yaml`` (:func:`config_diff`, a field missing on either side counts
as a mismatch) and adopted when they check out; ``python -m socialzoo.run_identity adopt
RUN_DIR ...`` (:mod:`socialzoo.experiments.run_dirs`) does the same for directories that
are not about to be resumed.

Summaries (``summary.json``) name the identity hash and the row count they summarise
(:func:`summary_stamp`), are written after the rows, and :func:`check_summary` tells
whether a summary still describes its directory.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import fcntl
import functools
import hashlib
import json
import math
import numbers
import os
import re
import subprocess
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from socialzoo.utils.io import atomic_write_text

FORMAT = "socialzoo.run_identity"
FORMAT_VERSION = 1
RECORD = "identity.json"
LOCK = ".lock"
KINDS = ("evaluate", "train", "learned_humans")
class RunMismatch(ValueError):
    """A run directory holds another setting than the one requested."""


class RunLocked(RuntimeError):
    """Another process holds the run directory's lock."""


# --------------------------------------------------------------------------- values

def run_name(checkpoint: str) -> str:
    """The trained run a checkpoint belongs to: ``<run>/checkpoints/best.pt`` (a train run)
    or ``<run>/best.pt`` (a shipped policy); ``""`` for none. Either separator is read."""
    if not checkpoint:
        return ""
    parts = checkpoint.replace("\\", "/").split("/")[:-1]
    if len(parts) >= 2 and parts[-1] == "checkpoints":
        return parts[-2]
    return parts[-1] if parts else ""


#: ``summary.json`` timings that are no phase of the run (a session's total, a fraction).
_NOT_PHASES = ("total_this_session", "cpu_steal_fraction_this_session")


def trained_seconds(timings: Mapping[str, Any]) -> float:
    """A run's seconds of training from its ``summary.json`` ``timings_s``: its phases
    summed over every resumed session (``total_this_session`` is only the last one's)."""
    return sum(v for k, v in timings.items()
               if k not in _NOT_PHASES and isinstance(v, int | float))


def canonical(value: Any) -> Any:
    """``value`` as plain JSON values with one spelling per number: mappings (keys as
    strings), lists, strings, bools, None, floats (every non-bool number; NaN as "nan")."""
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [canonical(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return canonical(dataclasses.asdict(value))
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, numbers.Real):
        number = float(value)
        return number if math.isfinite(number) else repr(number)
    if hasattr(value, "item"):  # numpy / torch scalars
        return canonical(value.item())
    return str(value)


def digest(value: Any, length: int = 16) -> str:
    """The first ``length`` hex digits of the sha256 of ``value``'s canonical JSON."""
    text = json.dumps(canonical(value), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:length]


def flatten(value: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}`` (an empty mapping stays one entry ``{}``)."""
    out: dict[str, Any] = {}
    for key, item in value.items():
        name = f"{prefix}{key}"
        if isinstance(item, Mapping) and item:
            out.update(flatten(item, name + "."))
        else:
            out[name] = item
    return out


@functools.lru_cache(maxsize=512)
def _file_sha256(path: str, size: int, mtime_ns: int) -> str:
    sha = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def file_sha256(path: str | os.PathLike) -> str:
    """sha256 (hex) of a file's content (cached by path, size and modification time);
    FileNotFoundError naming a missing file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{str(path)!r} does not exist (or is not a file)")
    stat = path.stat()
    return _file_sha256(str(path.resolve()), stat.st_size, stat.st_mtime_ns)


def code_version() -> str:
    """``socialzoo <version> (git <commit>[+dirty])``, or without git where there is none."""
    from socialzoo.utils.version import __version__

    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=10, check=True)
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return f"socialzoo {__version__}"
    return (f"socialzoo {__version__} (git {commit.stdout.strip()}"
            f"{'+dirty' if dirty.stdout.strip() else ''})")


def code_commit(version: str) -> str:
    """The git commit a :func:`code_version` string names (``"46195ac"``, or
    ``"46195ac+dirty"`` for a tree with uncommitted changes); ``""`` when it names none."""
    match = re.search(r"\(git ([0-9a-f]+(?:\+dirty)?)\)", str(version))
    return match.group(1) if match else ""


def recorded_commit(run_dir: str | os.PathLike, config: Mapping[str, Any]) -> str:
    """The commit that ran ``run_dir``: its config's ``study_commit`` where the launcher
    set one, else the commit in the code version its ``identity.json`` recorded when the
    run began (``""`` when neither says)."""
    stated = config.get("study_commit")
    if stated:
        return str(stated)
    try:
        data = json.loads((Path(run_dir) / RECORD).read_text())
    except (OSError, ValueError):
        return ""
    return code_commit(data.get("code_version", "")) if isinstance(data, Mapping) else ""


# --------------------------------------------------------------------------- configs

#: Per run kind: the top-level config keys that change results, the dotted keys among them
#: that do not (or that are the run's extent), and the keys a default run-directory name
#: already spells.
CONFIG_SECTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "evaluate": (("scenario", "human_model", "policy", "n_humans", "env", "checkpoint",
                  "seed_offset", "noise", "robot_visible"),
                 (),
                 ("policy.name", "scenario.name", "human_model.name", "n_humans", "noise")),
    "train": (("scenario", "human_model", "policy", "n_humans", "seed", "env", "il", "train",
               "ac", "final_eval_episodes"),
              ("train.episodes", "final_eval_episodes", "train.threads", "il.slots",
               "ac.slots", "policy.params"),  # policy.params: evaluate.py's options only
              ("policy.name", "scenario.name", "human_model.name", "n_humans", "seed")),
    "learned_humans": (("scenario", "human_model", "n_humans", "seed", "env", "mappo"),
                       ("mappo.iterations", "mappo.eval_episodes", "mappo.threads"),
                       ("scenario.name", "human_model.name", "n_humans", "seed")),
}
#: Config keys naming a checkpoint file: named by content in default directory names.
CHECKPOINT_KEYS = ("checkpoint", "il.checkpoint", "env.human_checkpoint")
#: Top-level keys of the evaluate / train configs that are EnvConfig options:
#: ``human_policy=learned`` means ``env.human_policy=learned``. Their default, null (or an
#: empty list), leaves the env's own value.
TOP_LEVEL_ENV_KEYS = ("human_policy", "human_checkpoint", "learned_humans")


def _plain(value: Any) -> Any:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(value, resolve=True) if OmegaConf.is_config(value) else value


def top_level_env_options(config: Mapping[str, Any], strict: bool = True) -> dict[str, Any]:
    """The env options a config gives as top-level keys (:data:`TOP_LEVEL_ENV_KEYS`), those
    that are set (not null, not an empty list).

    Raises:
        ValueError: (``strict``) a key is given both ways with different values, e.g.
            ``human_policy=learned`` and ``+env.human_policy=scripted`` (naming both).
    """
    env = _plain(config.get("env")) or {}
    out = {}
    for key in TOP_LEVEL_ENV_KEYS:
        value = _plain(config.get(key))
        if value is None or (isinstance(value, list | tuple) and not value):
            continue
        if strict and key in env and canonical(env[key]) != canonical(value):
            raise ValueError(f"{key}={value!r} and env.{key}={env[key]!r} disagree: give "
                             f"the option once ({key}=... or +env.{key}=...)")
        out[key] = value
    return out


def fold_env_keys(config: Mapping[str, Any]) -> dict[str, Any]:
    """A plain copy of ``config`` with its set top-level env keys moved into ``env`` (the
    top-level value wins) and the unset ones dropped: both spellings of an option compare
    and hash alike, and configs that leave them at their defaults are unchanged."""
    moved = top_level_env_options(config, strict=False)
    out = {k: _plain(v) for k, v in config.items() if k not in TOP_LEVEL_ENV_KEYS}
    if moved:
        out["env"] = {**(out.get("env") or {}), **moved}
    return out


def config_name_hash(kind: str, *, _root_: Any) -> str:
    """``${sz.run_hash:KIND}``: 8 hex digits of everything in a config that changes the
    results of a run of ``kind`` and that its default directory name does not spell (a
    checkpoint by its content when the file exists). The run's extent (trials, episodes,
    iterations) is left out, so an extended run finds its directory. A top-level env key
    (``human_policy=learned``, :data:`TOP_LEVEL_ENV_KEYS`) counts as its ``env.`` spelling;
    left at its default it adds nothing (directory names from before the key are kept)."""
    from omegaconf import OmegaConf

    if kind not in CONFIG_SECTIONS:
        raise ValueError(f"sz.run_hash: run kind must be one of {sorted(CONFIG_SECTIONS)}, "
                         f"got {kind!r}")
    sections, ignore, spelled = CONFIG_SECTIONS[kind]
    picked = {}
    for section in sections:
        if section in _root_:
            node = _root_[section]
            picked[section] = OmegaConf.to_container(node, resolve=True) \
                if OmegaConf.is_config(node) else node
    moved = top_level_env_options(_root_, strict=False)  # human_policy=... is env.human_policy
    if moved:
        picked["env"] = {**(picked.get("env") or {}), **moved}
    flat = {k: v for k, v in flatten(picked).items()
            if k not in spelled and not any(k == i or k.startswith(i + ".") for i in ignore)}
    for key in CHECKPOINT_KEYS:
        if isinstance(flat.get(key), str) and Path(flat[key]).is_file():
            flat[key] = "sha256:" + file_sha256(flat[key])
    return digest(flat, 8)


# --------------------------------------------------------------------------- identity

@dataclasses.dataclass(frozen=True)
class RunIdentity:
    """What a run directory holds (see the module docstring).

    Attributes:
        kind: "evaluate", "train" or "learned_humans".
        fields: flat ``{name: value}`` of everything that changes results.
        extent: how far the run goes ({"trials": n}, {"episodes": n}, {"iterations": n}).
    """

    kind: str
    fields: Mapping[str, Any]
    extent: Mapping[str, int] = dataclasses.field(default_factory=dict)
    #: Defaults of fields newer than some records: a stored record without such a field
    #: matches a request holding its default (the behaviour before the option existed).
    defaults: Mapping[str, Any] = dataclasses.field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"run kind must be one of {KINDS}, got {self.kind!r}")
        object.__setattr__(self, "fields", canonical(dict(self.fields)))
        object.__setattr__(self, "extent", {k: int(v) for k, v in self.extent.items()})
        object.__setattr__(self, "defaults", canonical(dict(self.defaults)))

    @property
    def hash(self) -> str:
        """16 hex digits identifying kind + fields (not the extent)."""
        return digest({"kind": self.kind, "fields": self.fields})

    def diff(self, other: RunIdentity) -> list[str]:
        """``"name: stored X, requested Y"`` for every field that differs (``other`` is the
        requested identity)."""
        if self.kind != other.kind:
            return [f"kind: stored {self.kind!r}, requested {other.kind!r}"]
        out = []
        for key in sorted(set(self.fields) | set(other.fields)):
            a = self.fields.get(key, _MISSING)
            b = other.fields.get(key, _MISSING)
            if a is _MISSING and key in other.defaults and b == other.defaults[key]:
                continue  # the stored run predates this option and had its default
            if a != b:
                out.append(f"{key}: stored {_show(a)}, requested {_show(b)}")
        return out

    def record(self) -> dict[str, Any]:
        return {"format": FORMAT, "format_version": FORMAT_VERSION, "kind": self.kind,
                "fields": dict(self.fields), "hash": self.hash, "extent": dict(self.extent),
                "code_version": code_version()}

    @classmethod
    def from_record(cls, data: Mapping[str, Any], source: str = "record") -> RunIdentity:
        if not isinstance(data, Mapping) or data.get("format") != FORMAT:
            raise ValueError(f"{source} is not a socialzoo run identity record")
        if data.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{source} has format version {data.get('format_version')!r}; "
                             f"this socialzoo reads version {FORMAT_VERSION}")
        identity = cls(data["kind"], data["fields"], data.get("extent") or {})
        if identity.hash != data.get("hash"):
            raise ValueError(f"{source} is damaged: its fields hash to {identity.hash}, it "
                             f"states {data.get('hash')!r}")
        return identity


class _Missing:
    def __repr__(self) -> str:
        return "(missing)"


_MISSING = _Missing()


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def read_identity(run_dir: str | os.PathLike) -> RunIdentity | None:
    """The identity record of a run directory (None when it has none); ValueError for a
    damaged record."""
    path = Path(run_dir) / RECORD
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except ValueError as exc:
        raise ValueError(f"{path} is not valid JSON ({exc}); delete it and run "
                         f"`python -m socialzoo.run_identity adopt {run_dir}`") from None
    return RunIdentity.from_record(data, str(path))


def write_identity(run_dir: str | os.PathLike, identity: RunIdentity) -> Path:
    path = Path(run_dir) / RECORD
    atomic_write_text(path, json.dumps(identity.record(), indent=2, sort_keys=True))
    return path


def config_diff(stored: Mapping[str, Any], current: Mapping[str, Any],
                sections: Sequence[str], ignore: Sequence[str] = ()) -> list[str]:
    """Field-by-field comparison of two resolved configs over ``sections`` (top-level keys
    that change results), leaving out ``ignore`` (dotted keys or prefixes). A field present
    on one side only counts as a difference. Returns ``"key: stored X, requested Y"``."""
    def pick(config: Mapping[str, Any]) -> dict[str, Any]:
        config = fold_env_keys(config)
        out = {}
        for section in sections:
            if section in config:
                value = config[section]
                out.update(flatten({section: value}) if isinstance(value, Mapping) and value
                           else {section: value})
        return {k: canonical(v) for k, v in out.items()
                if not any(k == i or k.startswith(i + ".") for i in ignore)}

    a, b = pick(stored), pick(current)
    return [f"{key}: stored {_show(a.get(key, _MISSING))}, requested "
            f"{_show(b.get(key, _MISSING))}"
            for key in sorted(set(a) | set(b)) if a.get(key, _MISSING) != b.get(key, _MISSING)]


def load_config(run_dir: str | os.PathLike) -> dict[str, Any] | None:
    """A run directory's ``config.yaml`` as plain values (None when missing)."""
    from omegaconf import OmegaConf

    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        return None
    try:
        return OmegaConf.to_container(OmegaConf.load(path), resolve=False) or {}
    except Exception as exc:  # malformed YAML
        raise ValueError(f"{path} is not a readable config ({exc})") from None


# --------------------------------------------------------------------------- the lock

@contextlib.contextmanager
def run_lock(run_dir: str | os.PathLike) -> Iterator[Path]:
    """Hold the exclusive lock of a run directory (``<run_dir>/.lock``, ``fcntl.flock``;
    the kernel drops it when the process dies, so a killed run leaves no stale lock).

    Raises:
        RunLocked: another process holds it (naming its PID).
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)  # not inherited by child processes
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            holder = _holder(path)
            raise RunLocked(f"run directory {run_dir} is in use by process {holder} (lock "
                            f"{path}); wait for it to finish, stop it, or write into another "
                            f"directory") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        try:
            yield path
        finally:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _holder(path: Path) -> str:
    try:
        text = path.read_text().strip()
    except OSError:
        text = ""
    return f"PID {text}" if text.isdigit() else "(unknown PID)"


# --------------------------------------------------------------------------- opening a run

def holds_results(run_dir: str | os.PathLike, markers: Iterable[str]) -> list[str]:
    """The result files (relative names from ``markers``) present in ``run_dir``."""
    run_dir = Path(run_dir)
    return [m for m in markers if (run_dir / m).exists()]


def open_run(run_dir: str | os.PathLike, identity: RunIdentity, markers: Sequence[str],
             legacy: Any = None, fresh_hint: str = "") -> str:
    """Check that ``run_dir`` may receive the run ``identity`` and write its record.

    Call it holding :func:`run_lock`. Returns "new" (no results there), "same" (results of
    this identity: resume them) or "adopted" (results without a record that check out
    against ``legacy()``, a callable returning the differing fields).

    Raises:
        RunMismatch: the directory holds another setting (each differing field named) or
            results without a record that cannot be checked.
    """
    run_dir = Path(run_dir)
    stored = read_identity(run_dir)
    present = holds_results(run_dir, markers)
    hint = fresh_hint or f"write into another directory or delete {run_dir} to start fresh"
    if stored is not None:
        diff = stored.diff(identity)
        if diff and present:
            raise RunMismatch(f"run directory {run_dir} holds another setting ({len(diff)} "
                              f"field(s) differ): " + "; ".join(diff) + f". {hint}")
        state = "same" if present else "new"
    elif present:
        diff = legacy() if legacy is not None else [
            f"{RECORD} is missing and this run cannot check the results {present}"]
        if diff:
            raise RunMismatch(f"run directory {run_dir} holds results {present} without an "
                              f"identity record, and they do not check out against this "
                              f"run: " + "; ".join(diff) + f". {hint}")
        state = "adopted"
    else:
        state = "new"
    write_identity(run_dir, identity)
    return state


def open_training_run(run_dir: str | os.PathLike, identity: RunIdentity,
                      markers: Sequence[str], what: str, resume: bool, legacy: Any = None,
                      config_yaml: str | None = None) -> str:
    """:func:`open_run` for a trainer (robot or crowd; call it holding :func:`run_lock`):
    a directory holding results is refused without ``resume``, so a finished run is never
    wiped; ``config_yaml`` goes to ``config.yaml`` once the directory checks out, and a
    ``summary.json`` is dropped (the run rewrites it when it ends). ``what`` names the run
    kind in the error ("a training run", "a learned-crowd run")."""
    run_dir = Path(run_dir)
    present = holds_results(run_dir, markers)
    if present and not resume:
        raise RunMismatch(f"run directory {run_dir} already holds {what} "
                          f"({', '.join(present)}); resume=true continues it (if it is this "
                          f"setting), or delete it / choose another hydra.run.dir to start "
                          f"fresh")
    state = open_run(run_dir, identity, markers, legacy=legacy,
                     fresh_hint=f"resume=false with another hydra.run.dir (or delete "
                                f"{run_dir}) starts fresh")
    if config_yaml is not None:
        atomic_write_text(run_dir / "config.yaml", config_yaml)
    if (run_dir / "summary.json").exists():
        (run_dir / "summary.json").unlink()
    return state


# --------------------------------------------------------------------------- summaries

def summary_stamp(identity: RunIdentity, rows: int) -> dict[str, Any]:
    """The fields a ``summary.json`` states about what it summarises."""
    return {"identity": identity.hash, "rows": int(rows), "extent": dict(identity.extent)}


def check_summary(run_dir: str | os.PathLike, summary: Mapping[str, Any],
                  csv_rows: int) -> list[str]:
    """Why ``summary`` (of ``run_dir``) does not describe the directory's results: its
    identity hash is not the directory's, its row count is not the ``csv_rows`` it should
    summarise, or its extent is not the directory's. Empty when it does (or when it
    predates identity records and states nothing to check)."""
    problems = []
    if "rows" in summary and int(summary["rows"]) != int(csv_rows):
        problems.append(f"summary.json summarises {summary['rows']} rows, episodes.csv holds "
                        f"{csv_rows}")
    if "identity" in summary:
        stored = read_identity(run_dir)
        if stored is None:
            problems.append(f"summary.json names identity {summary['identity']} but the "
                            f"directory has no {RECORD}")
        else:
            if stored.hash != summary["identity"]:
                problems.append(f"summary.json summarises setting {summary['identity']}, the "
                                f"directory holds {stored.hash}")
            if dict(summary.get("extent") or {}) != dict(stored.extent):
                problems.append(f"summary.json covers {summary.get('extent')}, the directory's "
                                f"run goes to {stored.extent} (unfinished: rerun it)")
    return problems
