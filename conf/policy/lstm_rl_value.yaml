# LSTM-RL, value-based (as the reference's software trained it: the same one-step
# look-ahead, ε-greedy and target network as CADRL/SARL).
# Evaluate: python evaluate.py policy=lstm_rl_value checkpoint=PATH
# Train: python train.py policy=lstm_rl_value (see conf/train.yaml).
name: lstm_rl_value
params:                 # robot-policy options for evaluate.py
  predictor: model      # the reference's test runs: the look-ahead queries the crowd's model
                        # (constant_velocity: CrowdNav's alternative, from the observation)
network:                # train.py: the value network (the reference's dims)
  lstm_hidden_dim: 50   # LSTM over the humans sorted by decreasing distance (closest last)
  mlp_dims: [150, 100, 100, 1]
training_humans: 5      # train.py's default n_humans for this policy
max_training_humans: null
