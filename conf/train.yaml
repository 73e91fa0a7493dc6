# Train a robot policy as the reference study: imitation warm start, then 10,000 RL
# episodes. CADRL / SARL / LSTM-RL value-based: socialzoo/rl/trainer.py; the actor-critic
# LSTM-RL (policy=lstm_rl): socialzoo/rl/ac_trainer.py.
#   python train.py                                   # SARL, HS scenario, HSFM humans
#   python train.py policy=cadrl human_model=sfm scenario=cc seed=1
#   python train.py il.episodes=20 il.epochs=2 train.episodes=50     # a short run
#   python train.py resume=true hydra.run.dir=runs/train/<run>        # continue from last.pt
#   python train.py human_policy=learned human_checkpoint=PATH        # among a learned crowd
#   python train.py device=cuda                                       # the learner on the GPU
defaults:
  - scenario: hs
  - human_model: hsfm
  - policy: sarl
  - _self_

n_humans: ${policy.training_humans}   # CADRL: 1, SARL: 5 (from conf/policy/)
seed: 0
device: cpu            # cpu | cuda | cuda:N: networks, replay, losses (the simulator stays on the CPU)
resume: false          # continue from <run dir>/checkpoints/last.pt (same options)
human_policy: null     # null: scripted (the human_model) | learned: the crowd of human_checkpoint
human_checkpoint: null # PATH of a learned crowd (train.py +experiment=learned_humans best.pt)
learned_humans: []     # with human_policy=learned: the humans it drives ([human_0,human_3]); []: all
env:                   # the training env (any socialzoo.envs.EnvConfig option)
  human_dt: 0.0125     # the study's training substep (its tests use 0.01)
  robot_visible: false # the study trains with the robot invisible to the humans
  reward_mode: lookahead
  action_type: discrete
il:                    # imitation learning
  episodes: 3000
  epochs: 50
  lr: 0.01
  momentum: 0.9
  batch_size: 100
  safety_space: 0.15   # m, the demonstrator's extra clearance
  demonstrator: crowd_model   # crowd_model (the robot moved by the crowd's model) | orca
  slots: 32            # demonstration episodes stepped together
  checkpoint: null     # PATH: warm start from this checkpoint (e.g. another run's il.pt)
train:                 # reinforcement learning
  episodes: 10000
  lr: 0.001
  momentum: 0.9
  batch_size: 100
  batches_per_episode: 100
  capacity: 100000
  target_update_interval: 50
  epsilon_start: 0.5
  epsilon_end: 0.1
  epsilon_decay: 4000
  val_interval: 1000
  val_episodes: 100
  checkpoint_interval: 200
  targets: at_insert   # at_insert (the reference) | at_sample (recomputed per batch)
  predictor: model     # humans' next state: model (the reference) | constant_velocity
  collector: process   # process (a worker process on the other core) | inline
  policy_lag: 1        # 1: collect episode k+1 while the updates of episode k run; 0: none
  threads: 1           # torch threads of the learner
  # +train.precision=bfloat16: the learner's batches under bfloat16 autocast (off by default;
  # native-bfloat16 hosts only; a separate run). Not set here, so float32 runs keep their hash.
ac:                    # actor-critic (policy=lstm_rl only): PPO + GAE, socialzoo.rl.actor_critic
  episodes_per_batch: 16
  slots: 16            # episodes stepped together while collecting
  epochs: 4
  minibatch_size: 256
  lr: 0.0003           # Adam
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.01
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
final_eval_episodes: 100   # greedy episodes of best.pt in the training env -> summary.json
progress: true
tensorboard: true

# Default run directories end with a short hash of every option that changes results and
# that the name does not spell (schedule, env.*, network, il.checkpoint content, ...; not
# train.episodes, so a longer schedule with resume=true finds its run).
hydra:
  run:
    dir: runs/train/${policy.name}_${scenario.name}_${human_model.name}_n${n_humans}_s${seed}_${sz.run_hash:train}
  sweep:
    dir: runs/train
    subdir: ${policy.name}_${scenario.name}_${human_model.name}_n${n_humans}_s${seed}_${sz.run_hash:train}
  job:
    chdir: false
