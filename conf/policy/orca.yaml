# ORCA robot: our ORCA solver toward the goal, with the humans as neighbours.
name: orca
params: {}
