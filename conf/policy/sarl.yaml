# SARL (trained value policy). Evaluate: python evaluate.py policy=sarl checkpoint=PATH
# Train: python train.py policy=sarl (see conf/train.yaml).
name: sarl
params:                 # robot-policy options for evaluate.py
  predictor: model      # the reference's test runs: the look-ahead queries the crowd's model
                        # (constant_velocity: CrowdNav's alternative, from the observation)
                        # also precision: bfloat16 (native-bfloat16 hosts only; README)
network:                # train.py: the value network (the reference's dims)
  mlp1_dims: [150, 100]
  mlp2_dims: [100, 50]
  attention_dims: [100, 100, 1]
  mlp3_dims: [150, 100, 100, 1]
training_humans: 5      # train.py's default n_humans for this policy
max_training_humans: null
