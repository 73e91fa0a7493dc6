"""SARL's fast forward against the literal network (or against bfloat16): the same greedy
decisions?

``SARLValueNet.forward`` evaluates the network in an algebraically equal, cheaper order
(about 22 % fewer FLOPs per decision at 15 humans; see :mod:`socialzoo.networks.sarl`) than
the textbook ``forward_reference``. Float32 sums in another order round differently, so a
near-tie between two actions can flip. This plays the study's test episodes with the
shipped SARL policy (the fast forward decides, as in the study) and, teacher-forced, scores
every decision's 81 candidates with both forwards: it counts the decisions whose greedy
action is the same, the largest value difference, and for each disagreement the gap
between the two best actions' values (a float32 round-off tie is ~1e-7).

``--against bfloat16`` scores the same decisions with the off-by-default
``precision="bfloat16"`` forward instead (the products in bfloat16 under autocast; only on
hosts with native bfloat16), the test of :mod:`socialzoo.networks.precision`'s rule that
bfloat16 is never used for reported numbers unless it keeps the decisions.

Settings: the SARL main block's scenarios (CC, PT) x test models (ORCA, SFM, HSFM) x 5 /
15 / 25 humans, ``--trials`` per setting (seeds 1000 + k), robot visible, the look-ahead
querying the crowd's model (the study's protocol). Writes JSON.

    python benchmarks/decision_agreement.py [--trials 20] [--sizes 5 15 25]
        [--against literal|bfloat16] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from pathlib import Path

import numpy as np
import torch

from socialzoo.experiments.evaluation import EvalSetting, build, run_episode
from socialzoo.networks.precision import check_precision
from socialzoo.utils.io import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
CHECKPOINT = ROOT / "checkpoints/sarl_hs_hsfm_n5_s0/best.pt"


AGAINST = ("literal", "bfloat16")


class TeacherForced:
    """Wraps a planner's ``evaluate``: the shipped float32 fast forward's result is returned
    (it decides); the literal forward (``against="literal"``) or the bfloat16 one
    (``"bfloat16"``) scores the same inputs beside it."""

    def __init__(self, planner, against: str = "literal") -> None:
        if against not in AGAINST:
            raise ValueError(f"against must be one of {AGAINST}, got {against!r}")
        self.planner, self.evaluate, self.against = planner, planner.evaluate, against
        self.decisions = self.same = 0
        self.max_value_diff = 0.0
        self.disagreement_gaps: list[float] = []
        planner.evaluate = self

    def _other(self, *inputs):
        if self.against == "bfloat16":
            own, self.planner.precision = self.planner.precision, "bfloat16"
            try:
                return self.evaluate(*inputs)
            finally:
                self.planner.precision = own
        network = self.planner.network
        network.forward = network.forward_reference
        try:
            return self.evaluate(*inputs)
        finally:
            del network.forward  # back to the class's (fast) forward

    def __call__(self, *inputs):
        fast = self.evaluate(*inputs)
        literal = self._other(*inputs)
        for values, reference, action, other in zip(fast.values, literal.values, fast.actions,
                                                    literal.actions, strict=True):
            self.decisions += 1
            self.same += int(action == other)
            self.max_value_diff = max(self.max_value_diff,
                                      float(np.abs(values - reference).max()))
            if action != other:
                top = np.sort(values)[-2:]
                self.disagreement_gaps.append(float(top[1] - top[0]))
        return fast


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--sizes", type=int, nargs="+", default=[5, 15, 25])
    parser.add_argument("--against", choices=AGAINST, default="literal",
                        help="what scores the decisions beside the shipped forward")
    parser.add_argument("--json", type=Path,
                        default=ROOT / "benchmarks/results/decision_agreement.json")
    args = parser.parse_args()
    if args.trials < 1:
        raise ValueError(f"--trials must be >= 1, got {args.trials}")
    torch.set_num_threads(1)
    if args.against == "bfloat16":
        check_precision("bfloat16", torch.device("cpu"))  # refused without native support
    rows = []
    print(f"{'setting':18s} {'decisions':>9s} {'same':>6s} {'max |dV|':>9s} {'gaps':s}")
    for scenario in ("cc", "pt"):
        for model in ("orca", "sfm", "hsfm"):
            for n in args.sizes:
                setting = EvalSetting(policy="sarl", trials=args.trials,
                                      policy_params={"predictor": "model"},  # the study's
                                      checkpoint=str(CHECKPOINT),
                                      env={"scenario": scenario, "human_model": model,
                                           "n_humans": n, "robot_visible": True})
                env, policy = build(setting)
                forced = TeacherForced(policy.planner, args.against)
                for k in range(args.trials):
                    run_episode(env, policy, setting.seed_offset + k)
                row = {"scenario": scenario, "human_model": model, "n_humans": n,
                       "trials": args.trials, "decisions": forced.decisions,
                       "same_action": forced.same,
                       "max_value_diff": forced.max_value_diff,
                       "disagreement_top2_gaps": forced.disagreement_gaps}
                rows.append(row)
                print(f"{scenario}_{model}_n{n:<10d} {forced.decisions:9d} {forced.same:6d} "
                      f"{forced.max_value_diff:9.1e} {forced.disagreement_gaps}", flush=True)
    decisions = sum(r["decisions"] for r in rows)
    same = sum(r["same_action"] for r in rows)
    print(f"all: {same} / {decisions} decisions identical ({same / decisions:.4%})")
    payload = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(),
                           "torch": torch.__version__, "torch_threads": 1},
               "checkpoint": str(CHECKPOINT.relative_to(ROOT)), "against": args.against,
               "decisions": decisions, "same_action": same, "rows": rows}
    atomic_write_text(args.json, json.dumps(payload, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
