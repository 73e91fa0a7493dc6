scenario:
  name: ccso
  params: {}
human_model:
  name: sfm
  params: {}
policy:
  name: orca
  params: {}
checkpoint: null
n_humans: 15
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
