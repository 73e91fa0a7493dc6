# SSP (simple safety policy): BP, but stops while a human is closer than safety_distance (m).
name: ssp
params:
  safety_distance: 0.2
