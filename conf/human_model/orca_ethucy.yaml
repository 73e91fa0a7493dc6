# Human motion model 'orca' calibrated on real pedestrians (ETH/UCY, every scene) by socialzoo.realism; see docs/realism.md. Other params: the spec defaults.
name: orca
params: {pref_speed: v_max, time_horizon: 0.3498951589035738, neighbor_dist: 3.750266451756083, radius_inflation: 0.0}
