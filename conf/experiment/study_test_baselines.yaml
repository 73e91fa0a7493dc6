# @package _global_
# The baselines BP, SSP and the ORCA robot x CC, PT x ORCA, SFM, HSFM x 5-25 humans: 90
# settings x 100 trials.
#   python evaluate.py -m +experiment=study_test_baselines [scale=0.1]
defaults:
  - study_test
  - _self_

checkpoint: null
study:
  run_name: ${policy.name}
  train_setting: null  # untrained
  trained_run: null

hydra:
  sweeper:
    params:
      policy: bp,ssp,orca
      scenario: cc,pt
      human_model: orca,sfm,hsfm
      n_humans: 5,10,15,20,25
