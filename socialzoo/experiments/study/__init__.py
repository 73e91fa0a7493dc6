"""The reference study as Hydra sweeps: planning, resumable running and the report.

    python -m socialzoo.study plan study_test [scale=0.1]       # every setting and its state
    python -m socialzoo.study run study_train scale=0.1         # train, completed runs skipped
    python -m socialzoo.study run study_test scale=0.1          # every test block
    python -m socialzoo.study report results/study/scale0.1 [runs/study/scale0.1/train]
    python -m socialzoo.study report docs/reproduction/scale0.05 --out ...   # regenerate

The study is defined by the experiment configs ``conf/experiment/study_*.yaml``: each is one
Hydra multirun (``train.py -m +experiment=study_train``, ``evaluate.py -m
+experiment=study_test_main``, ...) whose ``hydra.sweeper.params`` span one Cartesian block
of the study; ``study_test.yaml`` holds the test protocol shared by the test blocks and
lists them (``study.blocks``). ``run`` expands an experiment (with any overrides, sweeps
included) into its jobs exactly as Hydra's basic sweeper does, skips the jobs whose run
directory is complete, and launches the rest as ``train.py -m`` / ``evaluate.py -m``
multiruns (the fewest Cartesian sub-blocks that cover them) through the configured launcher
(local joblib by default, ``hydra/launcher=study_slurm`` or ``study_ray``). A partial run
resumes inside the job: evaluate.py runs only the missing trials, train.py continues from
``last.pt`` (the experiments set ``resume=true``). Test jobs whose checkpoint does not exist
yet are left out, so the tests of a partly trained study run what is there.

``report`` reads every evaluate run below the given directories (``summary.json``,
``config.yaml`` and ``episodes.csv``) into ``study_table.csv`` (one row per setting: the
setting, its training setting, mean / 95 % CI / count of every metric) and
``episodes/<run>.csv.gz`` (every episode, to be committed beside the table), checks the
paper's findings against the episodes (``findings.md``,
:mod:`socialzoo.experiments.findings`) and draws the study's figures into ``figures/``
(averaged as the study averages: success-only metrics over the successful episodes); train
runs found there go into ``training_table.csv`` and training-curve figures. A figure
without data is skipped with a logged note. Given a written
report instead of runs, it regenerates the findings, figures, model-card test tables
(``--cards``) and documents' generated blocks (``--docs``) from the committed tables and
episodes.

The configs' ``${sz.scaled:N,${scale}}`` (the ``scale`` knob) and ``${sz.jobs:K}`` come from
:mod:`socialzoo.experiments.resolvers`, registered on ``import socialzoo``.
"""

from socialzoo.experiments.study.cli import main
from socialzoo.experiments.study.compare import compare_episodes, compare_reports
from socialzoo.experiments.study.figures import BASELINES, LABELS, cross_model_ratios
from socialzoo.experiments.study.hydra_configs import (
    CONF_DIR,
    EXPERIMENT_DIR,
    ROOT,
    TEST_INDEX,
    SpawnableJobs,
    blocks,
    expand,
    experiment_names,
    primary_config,
    script,
)
from socialzoo.experiments.study.plan import (
    Job,
    job_configs,
    job_state,
    job_state_detail,
    plan,
    run_dir_of,
)
from socialzoo.experiments.study.report import (
    Report,
    generated_blocks,
    replace_block,
    report,
    run_summary,
    update_cards,
    update_documents,
)
from socialzoo.experiments.study.run import cover, run
from socialzoo.experiments.study.ship import ship_runs
from socialzoo.experiments.study.tables import (
    EPISODE_ARCHIVE,
    TABLE_COLUMNS,
    TRAINING_COLUMNS,
    collect,
    is_committed_report,
    parse_episode,
    read_episode_archives,
    read_table,
    run_name,
    summary_problems,
    write_episode_archives,
)

__all__ = [
    "BASELINES", "CONF_DIR", "EPISODE_ARCHIVE", "EXPERIMENT_DIR", "LABELS", "ROOT",
    "TABLE_COLUMNS", "TEST_INDEX", "TRAINING_COLUMNS", "Job", "Report", "SpawnableJobs",
    "blocks", "collect", "compare_episodes", "compare_reports", "cover", "cross_model_ratios",
    "expand", "experiment_names",
    "generated_blocks", "is_committed_report", "job_configs", "job_state", "job_state_detail",
    "main", "parse_episode", "plan", "primary_config", "read_episode_archives", "read_table",
    "replace_block", "report", "run", "run_dir_of", "run_name", "run_summary", "script",
    "ship_runs", "summary_problems", "update_cards", "update_documents",
    "write_episode_archives",
]
