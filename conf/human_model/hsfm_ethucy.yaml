# Human motion model 'hsfm' calibrated on real pedestrians (ETH/UCY, every scene) by socialzoo.realism; see docs/realism.md. Other params: the spec defaults.
name: hsfm
params: {tau: 0.05, A: 12.50836126063003, B: 0.5614041404503786, C: 1.3975060729259672, k_lambda: 0.1348911100882569}
