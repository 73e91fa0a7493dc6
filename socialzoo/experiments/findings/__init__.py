"""The reference study's findings, checked against a study's test results.

:func:`check_findings` takes the rows of a study's test results, either one per test setting
(:func:`socialzoo.experiments.study.collect` or
:func:`socialzoo.experiments.study.read_table`: each metric's mean, ``_ci95`` and
``_count``) or one per episode (``episodes.csv`` rows), and returns one
:class:`Finding` per claim of the paper ("A Comparative Study of Human Motion Models in
Reinforcement Learning Algorithms for Social Robot Navigation", Van Der Meer et al.; see
CITATION.cff). Each finding is a list of :class:`Part`: one per property the paper's
sentences state, each with the numbers it rests on. The verdict:

* ``reproduced``: every part holds;
* ``partly``: some parts hold;
* ``not``: none holds;
* ``no data``: the results lack the settings the claim is about (parts without data, e.g. a
  success-only metric of a group without successes, are left out of the verdict and say so).


Aggregation
-----------
Every number is pooled over the episodes of the population, as the paper averages ("each
curve is averaged over 5400 episodes"), not a mean of setting means. Success-only metrics
(:data:`socialzoo.metrics.SUCCESS_ONLY_METRICS`) are pooled over the successful episodes
alone, and every number is printed with the count of episodes it rests on, so a group whose
policies rarely succeed is visible. From per-setting rows the pooling is exact: a setting's
sum is ``mean * count`` and its sum of squares follows from its t half-width. Rates
(success, collision, timeout) carry a Wilson 95 % interval, the other metrics a Student-t
95 % interval. The verdict reads the pooled means; the intervals are printed beside them.

Decision rules (fixed before any result was read)
-------------------------------------------------
* Tolerance of a comparison: ``TOL_UNIT`` = 0.02 for metrics on [0, 1] (success,
  collision, timeout, SPL, space compliance, ratios); ``TOL_REL`` = 2 % of the larger
  magnitude for the others (time to goal, path length, speed, acceleration, jerk,
  minimum distance, return). Two values closer than the tolerance are a tie.
* Rank claims ("best", "highest", "lowest", "worst", "X better than Y", "SFM, then HSFM,
  then ORCA"): hold unless another group beats the named one by more than the tolerance
  (a tie does not contradict a rank).
* Change claims ("falls with density", "much larger differences"): hold only when the
  change exceeds the tolerance.
* Robustness claims ("comparable", "insensitive", "does not deteriorate"): a [0, 1] metric
  stays within ``ROBUST`` = 0.05, another metric within ``SLIGHT`` = 20 %; "slightly worse"
  is worse by at most ``SLIGHT``. "100 % success" is read as ≥ ``NEAR_ALL`` = 0.98, "a very
  high success rate" as ≥ ``VERY_HIGH`` = 0.9. "Failures are timeouts" holds when collisions
  are at most ``COLLISION_SHARE`` = 10 % of a policy's failures.
* Density: "with the number of humans" compares the smallest and the largest crowd of the
  population (5 and 25 humans in the study).

Populations: the *main matrix* is the trained policies (CADRL, LSTM-RL, SARL) of the 9
training settings (CC, PT, HS × ORCA, SFM, HSFM), tested in the 6 test settings (CC, PT ×
ORCA, SFM, HSFM) at every crowd size, robot visible, no noise. *SARL-HS* is SARL trained in
HS (three training models) on the main matrix.

Matched comparisons: a claim that compares groups (policies in F1; training scenarios in
F3, F9, F10; training models beside F4–F6) reads only the cells, the training and test
settings, that every compared group has (:func:`matched`). On the complete study this is
the whole population; while the study is in progress, a run that only some groups have yet
would otherwise weigh on one side alone (e.g. a CC-trained LSTM-RL against an HS-only
CADRL). Each population line names the training settings it rests on.

Training seeds: the paper trains every setting once, so every finding reads each training
setting's first run, its lowest training seed (:func:`first_seeds`; a study run's name ends
in ``_s<seed>``). When a training model of SARL-HS has further runs, F4–F6, which compare
training models, also read them as a seed spread (``Finding.seeds``, "Over training seeds"
in ``findings.md``): each part is checked on every choice of one run per training model
(how many of the choices it holds in) and on all runs pooled, with every run's value, the
runs compared on the test settings all of them have. The verdict stays the first runs'.

The findings themselves are listed in :mod:`socialzoo.experiments.findings.checks`.
"""

from __future__ import annotations

from socialzoo.experiments.findings.checks import CHECKS, check_findings
from socialzoo.experiments.findings.parts import (
    Finding,
    Part,
    findings_markdown,
    not_worse,
    rank_part,
    reading,
    tolerance,
)
from socialzoo.experiments.findings.pooling import (
    BASELINES,
    HIGHER_IS_BETTER,
    MODELS,
    RATES,
    TRAIN_SCENARIOS,
    TRAINED,
    UNIT_METRICS,
    UNSEEN,
    VERDICTS,
    Row,
    Stat,
    by,
    density_change,
    first_seeds,
    main_matrix,
    matched,
    pooled,
    sarl_hs,
    train_seed,
)

__all__ = ["BASELINES", "CHECKS", "HIGHER_IS_BETTER", "MODELS", "RATES", "TRAINED",
           "TRAIN_SCENARIOS", "UNIT_METRICS", "UNSEEN", "VERDICTS", "Finding", "Part", "Row",
           "Stat", "by", "check_findings", "density_change", "findings_markdown",
           "first_seeds", "main_matrix", "matched", "not_worse", "pooled", "rank_part",
           "reading", "sarl_hs", "tolerance", "train_seed"]

