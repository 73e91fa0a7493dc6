# BP (blind policy): straight to the goal at v_max, ignoring humans.
name: bp
params: {}
