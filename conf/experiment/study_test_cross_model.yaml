# @package _global_
# The cross-model tests of the study's normalised curves on their own: SARL trained in HS
# with each human model, tested in CC with each human model, 5-25 humans: 45 settings x 100
# trials. A subset of study_test_main (same directories), for a reduced study that has only
# the SARL-HS policies; not in study_test's block list.
#   python evaluate.py -m +experiment=study_test_cross_model [scale=0.1]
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
      scenario: cc
      human_model: orca,sfm,hsfm
      n_humans: 5,10,15,20,25
