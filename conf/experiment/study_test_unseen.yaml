# @package _global_
# Scenarios never used in training: every trained SARL (9 training settings) x PeT, RC, CN
# with HSFM humans x 5-25 humans: 135 settings x 100 trials.
#   python evaluate.py -m +experiment=study_test_unseen [scale=0.1]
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
      study.train_setting: cc_orca,cc_sfm,cc_hsfm,pt_orca,pt_sfm,pt_hsfm,hs_orca,hs_sfm,hs_hsfm
      scenario: pet,rc,cn
      human_model: hsfm
      n_humans: 5,10,15,20,25
