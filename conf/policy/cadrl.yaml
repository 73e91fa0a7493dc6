# CADRL (trained value policy). Evaluate: python evaluate.py policy=cadrl checkpoint=PATH
# Train: python train.py policy=cadrl (trained with 1 human, tested with any number).
name: cadrl
params:                 # robot-policy options for evaluate.py
  predictor: model      # the reference's test runs: the look-ahead queries the crowd's model
                        # (constant_velocity: CrowdNav's alternative, from the observation)
network:                # train.py: the value network (the reference's dims)
  mlp_dims: [150, 100, 100, 1]
training_humans: 1      # train.py's default n_humans for this policy
max_training_humans: 1  # the reference trains CADRL with one human; more is refused
