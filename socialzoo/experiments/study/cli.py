"""``python -m socialzoo.study``: plan, run, report and ship the study from the command
line."""

from __future__ import annotations

import argparse
import logging
import sys
from collections import defaultdict
from collections.abc import Sequence

from socialzoo.experiments.study.compare import compare_reports, comparison_text
from socialzoo.experiments.study.hydra_configs import experiment_names
from socialzoo.experiments.study.plan import plan
from socialzoo.experiments.study.report import report
from socialzoo.experiments.study.run import run
from socialzoo.experiments.study.ship import ship_runs
from socialzoo.experiments.study_time import (
    CONCURRENCY,
    EVAL_RATES,
    TRAIN_RATES,
    describe,
    load_rates,
    predict,
)

log = logging.getLogger(__name__)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m socialzoo.study",
                                     description="The reference study as Hydra sweeps.")
    sub = parser.add_subparsers(dest="command", required=True)
    p_plan = sub.add_parser("plan", help="list an experiment's jobs and their state")
    p_run = sub.add_parser("run", help="run an experiment, skipping completed jobs")
    for p in (p_plan, p_run):
        p.add_argument("experiment", help=f"one of {experiment_names()}")
        p.add_argument("overrides", nargs="*", help="Hydra overrides (sweeps allowed)")
    p_plan.add_argument("--eval-rates", default=str(EVAL_RATES), metavar="JSON",
                        help="test-episode rates of this host (benchmarks/eval_speed.py)")
    p_plan.add_argument("--train-rates", default=str(TRAIN_RATES), metavar="JSON",
                        help="training rates of this host (benchmarks/train_speed.py)")
    p_plan.add_argument("--concurrency-rates", default=str(CONCURRENCY), metavar="JSON",
                        help="jobs-at-once speed-ups of this host "
                             "(benchmarks/concurrency.py)")
    p_run.add_argument("--dry-run", action="store_true", help="print the commands only")
    p_run.add_argument("--keep-going", action="store_true",
                       help="run the other multiruns when one fails")
    p_compare = sub.add_parser("compare", help="two written reports' episodes side by side "
                                               "(does a rerun give the same episodes?)")
    p_compare.add_argument("old", help="a written report (study_table.csv and episodes/)")
    p_compare.add_argument("new", help="the report to compare it with")
    p_report = sub.add_parser("report", help="tables and figures from the runs")
    p_report.add_argument("runs_dirs", nargs="+", help="directories with evaluate/train runs")
    p_report.add_argument("--out", default=None, help="output dir (default FIRST_DIR/report)")
    p_report.add_argument("--pdf", action="store_true", help="also write PDF figures")
    p_report.add_argument("--no-figures", action="store_true",
                          help="tables, findings, cards and documents only")
    p_report.add_argument("--cards", nargs="+", default=[], metavar="FOLDER",
                          help="folders of shipped policies whose MODEL_CARD.md get the "
                               "test table of their run")
    p_report.add_argument("--docs", nargs="+", default=[], metavar="FILE",
                          help="Markdown files whose generated blocks are rewritten")
    p_report.add_argument("--replace", action="store_true",
                          help="a setting both in a written report and a run tree is the run "
                               "tree's (a rerun test block); refused without it")
    p_report.add_argument("--training-table", nargs="+", default=[], metavar="CSV",
                          dest="training_tables",
                          help="training_table.csv of an earlier report: its training "
                               "runs join this one (tests rerun against shipped policies)")
    p_ship = sub.add_parser("ship", help="copy finished runs' best.pt with a model card each")
    p_ship.add_argument("runs", nargs="+", help="train run directories (or folders of them)")
    p_ship.add_argument("--out", required=True, help="destination, one sub-folder per run")
    args, extra = parser.parse_known_args(argv)
    if extra and (args.command in ("report", "ship", "compare")
                  or any(e.startswith("-") for e in extra)):
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    if extra:  # overrides after an option: `run --dry-run EXP a=1 --keep-going b=2`
        args.overrides = [*args.overrides, *extra]
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        if args.command == "plan":
            jobs = plan(args.experiment, args.overrides)
            for job in jobs:
                print(f"{job.status:13s} {job.done:>6d}/{job.total:<6d} {job.run_dir}"
                      + (f"  ({job.detail})" if job.detail else ""))
            counts: dict[str, int] = defaultdict(int)
            for job in jobs:
                counts[job.status] += 1
            print(f"{len(jobs)} jobs: " + ", ".join(f"{n} {s}" for s, n in sorted(
                counts.items())))
            eval_speed, train_speed, concurrency, sources = load_rates(
                args.eval_rates, args.train_rates, args.concurrency_rates)
            print(describe(predict([job.cost() for job in jobs], eval_speed, train_speed,
                                   concurrency), sources))
        elif args.command == "run":
            cmds = run(args.experiment, args.overrides, dry_run=args.dry_run,
                       keep_going=args.keep_going)
            if args.dry_run:
                for cmd in cmds:
                    print(" ".join(cmd))
            elif not cmds:
                print("nothing to run: every job is complete")
        elif args.command == "compare":
            print(comparison_text(compare_reports(args.old, args.new)), end="")
        elif args.command == "ship":
            for path in ship_runs(args.runs, args.out):
                print(path)
        else:
            result = report(args.runs_dirs, args.out, pdf=args.pdf,
                            figures=not args.no_figures, cards=args.cards,
                            documents=args.docs, training_tables=args.training_tables,
                            replace=args.replace)
            print(result.table)
            if result.training_table is not None:
                print(result.training_table)
            if result.findings is not None:
                print(result.findings)
            for path in [*result.cards, *result.figures]:
                print(path)
    except (ValueError, FileNotFoundError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
