# Crowd rollout: the humans of one scenario episode under one motion model (no robot).
#   python simulate.py scenario=pt human_model=sfm n_humans=10 seed=3
defaults:
  - scenario: cc
  - human_model: hsfm
  - _self_

n_humans: 5
seed: 0
duration: 30.0       # s of simulated time
dt: 0.01             # s, human substep
robot_step: 0.25     # s, scenario rules (goal lists, respawns) apply at this period
figure: true         # write trajectory.png next to trajectory.npz

hydra:
  run:
    dir: outputs/simulate/${scenario.name}_${human_model.name}_n${n_humans}_s${seed}
  job:
    chdir: false
