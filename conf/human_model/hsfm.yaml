# Human motion model 'hsfm' (socialzoo.sim); params override the spec defaults by name.
name: hsfm
params: {}
