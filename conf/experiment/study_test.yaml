# @package _global_
# The study's test protocol, shared by its test blocks (conf/experiment/study_test_*.yaml),
# and the list of those blocks. One Hydra multirun is one Cartesian product, so the study's
# tests are five of them; run them all (completed settings skipped) with
#   python -m socialzoo.study run study_test [scale=0.1] [hydra/launcher=study_slurm]
# or one block with
#   python evaluate.py -m +experiment=study_test_main [scale=0.1]
# (this file alone is not a sweep: it leaves study.run_name to the blocks).
#
# A trained policy is found by name: ${study.train_dir}/<policy>_<train_setting>_n<N>_s<seed>/
# checkpoints/best.pt, train_setting = <training scenario>_<training model> (e.g. hs_hsfm), N
# the policy's training_humans, as conf/experiment/study_train.yaml writes them. Results go
# to ${study.results_dir}/<policy or trained run>/<scenario>_<model>_n<N>_noise<sigma>/; a
# setting shared by two blocks (e.g. noise 0 and the main matrix) is one directory, run once.
#
# scale multiplies the trials (100, rounded, at least 1); trial k is still seeded 1000 + k.
defaults:
  - override /hydra/launcher: study_local

scale: 1.0
trials: ${sz.scaled:100,${scale}}
workers: 1             # one process per setting: the launcher runs settings in parallel
batch_size: 8          # trials in lockstep: the same rows as one at a time, up to 1.6x faster
                       # (benchmarks/lockstep_speed.py, docs/performance.md)
progress: false

study:
  blocks: [study_test_main, study_test_baselines, study_test_unseen, study_test_obstacles,
           study_test_noise]
  train_dir: runs/study/scale${scale}/train
  results_dir: results/study/scale${scale}
  train_setting: hs_hsfm
  train_seed: 0
  trained_run: ${policy.name}_${study.train_setting}_n${policy.training_humans}_s${study.train_seed}
  run_name: ???        # set by each block: ${study.trained_run} or ${policy.name}
  jobs: ${sz.jobs:1}   # local jobs at once: one per core
  cpus_per_job: 1
  mem_gb: 4
  slurm_timeout_min: 240

hydra:
  callbacks:       # lets jobs in joblib workers spawn processes (collector, pools)
    spawnable_jobs:
      _target_: socialzoo.experiments.study.SpawnableJobs
  sweep:
    dir: ${study.results_dir}
    subdir: ${study.run_name}/${scenario.name}_${human_model.name}_n${n_humans}_noise${noise}
