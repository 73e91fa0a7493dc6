# @package _global_
# Every trained policy (3 policies x 9 training settings) x CC, PT x ORCA, SFM, HSFM x 5-25
# humans: 810 settings x 100 trials. It holds the cross-scenario tests (CC-trained on PT and
# vice versa) and the cross-model tests (trained in one model, tested in another).
#   python evaluate.py -m +experiment=study_test_main [scale=0.1] [policy=sarl]
defaults:
  - study_test
  - _self_

checkpoint: ${study.train_dir}/${study.trained_run}/checkpoints/best.pt
study:
  run_name: ${study.trained_run}

hydra:
  sweeper:
    params:
      policy: cadrl,lstm_rl,sarl
      study.train_setting: cc_orca,cc_sfm,cc_hsfm,pt_orca,pt_sfm,pt_hsfm,hs_orca,hs_sfm,hs_hsfm
      scenario: cc,pt
      human_model: orca,sfm,hsfm
      n_humans: 5,10,15,20,25
