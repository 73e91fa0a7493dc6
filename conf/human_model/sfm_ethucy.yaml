# Human motion model 'sfm' calibrated on real pedestrians (ETH/UCY, every scene) by socialzoo.realism; see docs/realism.md. Other params: the spec defaults.
name: sfm
params: {tau: 0.05, A: 10.0, B: 0.07225824566108316, C: 1.0045352865147124}
