# Evaluate a robot policy on one test setting (the study's protocol: trial k seeded 1000 + k).
#   python evaluate.py policy=ssp scenario=pt human_model=sfm n_humans=15
#   python evaluate.py --multirun policy=bp,ssp,orca scenario=cc,pt \
#       human_model=orca,sfm,hsfm n_humans=5,10,15,20,25
#   python evaluate.py policy=orca human_policy=learned \
#       human_checkpoint=checkpoints/crowds/learned_humans_cc_hsfm_n5_s0/best.pt   # a learned crowd
defaults:
  - scenario: cc
  - human_model: hsfm
  - policy: bp
  - _self_

checkpoint: null       # trained policy file (learned policies only)
n_humans: 5
trials: 100
seed_offset: 1000
noise: 0.0             # Gaussian sigma as a fraction of relative position/velocity
robot_visible: true    # the study's tests: humans see the robot
human_policy: null     # null: scripted (the human_model) | learned: the crowd of human_checkpoint
human_checkpoint: null # PATH of a learned crowd (train.py +experiment=learned_humans best.pt)
learned_humans: []     # with human_policy=learned: the humans it drives ([human_0,human_3]); []: all
env: {}                # any other socialzoo.envs.EnvConfig option; it overrides the groups,
                       # e.g. per-human models: '+env.human_model=[orca,sfm,hsfm,sfm,orca]'
device: cpu            # cpu | cuda | cuda:N: a learned policy's network (the simulator stays on the CPU)
workers: 2             # worker processes
batch_size: 1          # trials per worker stepped together, one policy call per step
                       # (socialzoo.experiments.lockstep; 1: one at a time); not part of the setting
save_episodes: 0       # save the first N trials as GIF + trajectory figure
progress: true

# Default run directories end with a short hash of every option that changes results and
# that the name does not spell (checkpoint content, env.*, robot_visible, seed_offset, ...).
hydra:
  run:
    dir: results/evaluate/${policy.name}/${scenario.name}_${human_model.name}_n${n_humans}_noise${noise}_${sz.run_hash:evaluate}
  sweep:
    dir: results/evaluate
    subdir: ${policy.name}/${scenario.name}_${human_model.name}_n${n_humans}_noise${noise}_${sz.run_hash:evaluate}
  job:
    chdir: false
