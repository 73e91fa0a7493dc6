# @package _global_
# Measurement noise: SARL trained in HS with each human model, tested in CC and PT with 15
# HSFM humans, Gaussian sigma in {0, 0.05, 0.1, 0.2, 0.3} of the relative position and
# velocity: 30 settings x 100 trials (sigma 0 is shared with study_test_main).
#   python evaluate.py -m +experiment=study_test_noise [scale=0.1]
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
      study.train_setting: hs_orca,hs_sfm,hs_hsfm
      scenario: cc,pt
      human_model: hsfm
      n_humans: 15
      noise: 0.0,0.05,0.1,0.2,0.3
