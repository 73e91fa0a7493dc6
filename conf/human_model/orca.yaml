# Human motion model 'orca' (socialzoo.sim): our RVO2 port; params override the spec defaults by name,
# e.g. params: {backend: rvo2} for the compiled RVO2 (pip install 'socialzoo[rvo2]').
name: orca
params: {}
