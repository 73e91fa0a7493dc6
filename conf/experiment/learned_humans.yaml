# @package _global_
# Train a learned crowd: the `human` group with multi-agent PPO (socialzoo.rl.human_trainer,
# socialzoo.rl.mappo): shared MultiAgentMLP actor (tanh-normal goal-frame intent), MAPPO or
# IPPO critic, ClipPPOLoss + GAE, n_envs crowds stepped together.
#   python train.py +experiment=learned_humans                            # CC, 5 HSFM humans, no robot
#   python train.py +experiment=learned_humans mappo.critic=ippo human_model=sfm
#   python train.py +experiment=learned_humans env.robot=true mappo.robot_policy=orca   # with a robot
#   python train.py +experiment=learned_humans mappo.iterations=5 mappo.eval_episodes=4  # smoke run
#   python train.py +experiment=learned_humans device=cuda                 # actor, critic, PPO on the GPU
#   python train.py +experiment=learned_humans resume=true hydra.run.dir=runs/train/<run>
# The run dir's checkpoints/best.pt drives a crowd anywhere (evaluate.py, train.py, the env):
#   human_policy=learned human_checkpoint=PATH [learned_humans=[human_0,human_3]]
defaults:
  - override /scenario: cc

n_humans: 5
env:
  robot: false             # humans only: an episode ends when every human reached its first goal
  human_dt: 0.01
  robot_visible: false     # (with env.robot=true: whether the humans see the robot)
  reward_mode: substeps
  action_type: continuous
  time_limit: 30.0
  human_reward:            # socialzoo.envs.human_reward (HUMAN_REWARD_LEARNED)
    progress: 1.0
    arrival: 1.0
    collision: -0.25
    discomfort: -0.5
    discomfort_dist: 0.2
    effort: -0.01
mappo:
  n_envs: 16
  steps_per_batch: 64
  iterations: 300
  epochs: 4
  minibatch_size: 256
  lr: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.001
  critic_coeff: 1.0
  max_grad_norm: 1.0
  critic: mappo            # mappo (centralised critic) | ippo (decentralised)
  hidden: [128, 128]
  n_neighbors: 4
  robot_policy: null       # with env.robot=true: a baseline robot policy (orca, ssp, bp)
  robot_policy_params: {}
  checkpoint_interval: 10
  eval_episodes: 100
  threads: 1

hydra:
  run:
    dir: runs/train/learned_humans_${scenario.name}_${human_model.name}_n${n_humans}_s${seed}_${sz.run_hash:learned_humans}
  sweep:
    dir: runs/train
    subdir: learned_humans_${scenario.name}_${human_model.name}_n${n_humans}_s${seed}_${sz.run_hash:learned_humans}
