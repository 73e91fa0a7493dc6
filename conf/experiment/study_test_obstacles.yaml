# @package _global_
# Static obstacles: SARL trained in CC with HSFM humans (no obstacles), tested in CC and in
# CCSO (CC with three static discs), HSFM humans, 5-25 humans: 10 settings x 100 trials (the
# CC half is shared with study_test_main).
#   python evaluate.py -m +experiment=study_test_obstacles [scale=0.1]
defaults:
  - study_test
  - _self_

checkpoint: ${study.train_dir}/${study.trained_run}/checkpoints/best.pt
study:
  run_name: ${study.trained_run}

hydra:
  sweeper:
    params:
      policy: sarl
      study.train_setting: cc_hsfm
      scenario: cc,ccso
      human_model: hsfm
      n_humans: 5,10,15,20,25
