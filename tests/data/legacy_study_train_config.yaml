scenario:
  name: hs
  params: {}
human_model:
  name: orca
  params: {}
policy:
  name: sarl
  params: {}
  network:
    mlp1_dims:
    - 150
    - 100
    mlp2_dims:
    - 100
    - 50
    attention_dims:
    - 100
    - 100
    - 1
    mlp3_dims:
    - 150
    - 100
    - 100
    - 1
  training_humans: 5
  max_training_humans: null
n_humans: 5
seed: 0
resume: true
env:
  human_dt: 0.0125
  robot_visible: false
  reward_mode: lookahead
  action_type: discrete
il:
  episodes: 3000
  epochs: 50
  lr: 0.01
  momentum: 0.9
  batch_size: 100
  safety_space: 0.15
  demonstrator: crowd_model
  slots: 32
  checkpoint: null
train:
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
  targets: at_insert
  predictor: model
  collector: process
  policy_lag: 1
  threads: 1
ac:
  episodes_per_batch: 16
  slots: 16
  epochs: 4
  minibatch_size: 256
  lr: 0.0003
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.01
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
final_eval_episodes: 100
progress: false
tensorboard: true
scale: 1.0
study:
  train_dir: runs/study/scale1.0/train
  jobs: 1
  cpus_per_job: 2
  mem_gb: 8
  slurm_timeout_min: 1440
  slurm_max_num_timeout: 5
study_commit: d68e6aa
