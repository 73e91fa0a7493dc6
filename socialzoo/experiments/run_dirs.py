"""``python -m socialzoo.run_identity``: a run directory's identity record from the command
line: ``adopt`` a directory written before records existed (when its results check out
against its ``config.yaml``), ``show`` a record. The records themselves are
:mod:`socialzoo.utils.run_dirs`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from socialzoo.utils.run_dirs import (
    RECORD,
    RunIdentity,
    RunMismatch,
    load_config,
    read_identity,
    run_lock,
    write_identity,
)


def adopt(run_dir: str | os.PathLike, dry_run: bool = False) -> RunIdentity:
    """Write the identity record of a run directory written before records existed, from
    its ``config.yaml``, after checking that its results belong to that config.

    Raises:
        RunMismatch / ValueError / FileNotFoundError: it does not check out (naming why).
    """
    run_dir = Path(run_dir)
    config = load_config(run_dir)
    if config is None:
        raise FileNotFoundError(f"{run_dir} has no config.yaml: its setting is unknown")
    if "mappo" in config:
        from socialzoo.rl.human_trainer import adoption_identity
    elif "trials" in config:
        from socialzoo.experiments.evaluation import adoption_identity
    elif "train" in config:
        from socialzoo.rl.settings import adoption_identity
    else:
        raise ValueError(f"{run_dir}/config.yaml is neither an evaluate nor a train config")
    with run_lock(run_dir):
        identity, problems = adoption_identity(run_dir, config)
        stored = read_identity(run_dir)
        if stored is not None:
            diff = stored.diff(identity)
            if diff:
                raise RunMismatch(f"{run_dir}/{RECORD} disagrees with its config.yaml: "
                                  + "; ".join(diff))
        if problems:
            raise RunMismatch(f"{run_dir} does not check out against its config.yaml: "
                              + "; ".join(problems))
        if not dry_run:
            write_identity(run_dir, identity)
    return identity


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m socialzoo.run_identity",
        description="Run directory identity records (identity.json).")
    sub = parser.add_subparsers(dest="command", required=True)
    p_adopt = sub.add_parser("adopt", help="write the record of run directories written "
                                           "before records existed, when they check out")
    p_adopt.add_argument("run_dirs", nargs="+")
    p_adopt.add_argument("--dry-run", action="store_true", help="check only")
    p_show = sub.add_parser("show", help="print a run directory's identity record")
    p_show.add_argument("run_dirs", nargs="+")
    args = parser.parse_args(argv)
    failed = 0
    for run_dir in args.run_dirs:
        try:
            if args.command == "adopt":
                identity = adopt(run_dir, dry_run=args.dry_run)
                print(f"{'checks out' if args.dry_run else 'adopted'} {run_dir}: "
                      f"{identity.kind} {identity.hash}")
            else:
                identity = read_identity(run_dir)
                print(f"{run_dir}: " + ("no identity record" if identity is None else
                                        json.dumps(identity.record(), indent=2)))
        except (ValueError, FileNotFoundError, RuntimeError) as error:
            print(f"error: {error}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
