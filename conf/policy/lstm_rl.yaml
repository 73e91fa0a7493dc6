# LSTM-RL, actor-critic (as the study describes it: one network, a value head and a
# categorical policy over the 81 actions; greedy at test time). See socialzoo/rl/actor_critic.py.
# Evaluate: python evaluate.py policy=lstm_rl checkpoint=PATH
# Train: python train.py policy=lstm_rl (see conf/train.yaml).
name: lstm_rl
params: {}              # robot-policy options for evaluate.py (none)
network:                # train.py: the actor-critic network (the reference's trunk)
  lstm_hidden_dim: 50   # LSTM over the humans sorted by decreasing distance (closest last)
  mlp_dims: [150, 100, 100]   # trunk; then value head (1) and policy head (n_actions)
  n_actions: 81
training_humans: 5      # train.py's default n_humans for this policy
max_training_humans: null
