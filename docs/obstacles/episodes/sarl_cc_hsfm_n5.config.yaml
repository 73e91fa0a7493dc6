scenario:
  name: cc
  params: {}
human_model:
  name: hsfm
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
checkpoint: checkpoints/sarl_hs_hsfm_n5_s0/best.pt
n_humans: 5
trials: 100
seed_offset: 1000
noise: 0.0
robot_visible: true
human_policy: null
human_checkpoint: null
learned_humans: []
env: {}
device: cpu
workers: 1
batch_size: 1
save_episodes: 0
progress: false
