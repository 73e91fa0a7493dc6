# Human motion model 'sfm' (socialzoo.sim); params override the spec defaults by name.
name: sfm
params: {}
