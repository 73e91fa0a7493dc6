# @package _global_
# The study's 27 training settings: {CADRL, LSTM-RL, SARL} x {ORCA, SFM, HSFM} x {CC, PT, HS}
# on the reference schedule (conf/train.yaml), CADRL with 1 human and the others with 5 (each
# policy's training_humans, conf/policy/).
#   python train.py -m +experiment=study_train                 # reference scale, local jobs
#   python train.py -m +experiment=study_train scale=0.1       # 10 % of the episodes
#   python train.py -m +experiment=study_train policy=sarl scenario=hs   # a subset
#   python train.py -m +experiment=study_train hydra/launcher=study_slurm  # or study_ray
#   python -m socialzoo.study run study_train scale=0.1        # the same, completed runs skipped
# Runs go to ${study.train_dir}/<policy>_<scenario>_<model>_n<N>_s<seed>/ (checkpoints/best.pt
# is what conf/experiment/study_test*.yaml evaluate). resume=true: a re-launched sweep
# continues every run from its last.pt (a completed run only repeats its final evaluation;
# `socialzoo.study run` skips it).
#
# scale multiplies every episode count of the schedule (rounded, at least 1): il.episodes
# (3000), train.episodes (10000), train.epsilon_decay (4000), train.val_interval (1000),
# train.val_episodes (100) and final_eval_episodes (100). Epochs, batches, replay capacity,
# learning rates, the target-update and checkpoint intervals are not scaled.
defaults:
  - override /hydra/launcher: study_local

scale: 1.0
resume: true
progress: false
il:
  episodes: ${sz.scaled:3000,${scale}}
train:
  episodes: ${sz.scaled:10000,${scale}}
  epsilon_decay: ${sz.scaled:4000,${scale}}
  val_interval: ${sz.scaled:1000,${scale}}
  val_episodes: ${sz.scaled:100,${scale}}
final_eval_episodes: ${sz.scaled:100,${scale}}

study:
  train_dir: runs/study/scale${scale}/train
  # Local jobs at once: one per core. A run is a learner and a collector process, yet two
  # runs on two cores trained 1.35-1.6x the RL episodes per hour of one run alone, and a
  # second learner thread does not pay (0.65-0.9x): benchmarks/concurrency.py,
  # docs/performance.md.
  jobs: ${sz.jobs:1}
  cpus_per_job: 1              # SLURM cpus_per_task / Ray num_cpus
  mem_gb: 8
  slurm_timeout_min: 1440
  slurm_max_num_timeout: 5     # requeues after a time-out (the run resumes from last.pt)

hydra:
  callbacks:       # lets jobs in joblib workers spawn processes (collector, pools)
    spawnable_jobs:
      _target_: socialzoo.experiments.study.SpawnableJobs
  sweep:
    dir: ${study.train_dir}
    subdir: ${policy.name}_${scenario.name}_${human_model.name}_n${n_humans}_s${seed}
  sweeper:
    params:
      policy: cadrl,lstm_rl,sarl
      human_model: orca,sfm,hsfm
      scenario: cc,pt,hs
