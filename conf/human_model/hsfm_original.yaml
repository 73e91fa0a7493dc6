# Human motion model 'hsfm_original' (socialzoo.sim); params override the spec defaults by name.
name: hsfm_original
params: {}
