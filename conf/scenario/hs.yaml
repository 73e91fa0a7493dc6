# Scenario 'hs' (socialzoo.scenarios); params override the generator's defaults.
name: hs
params: {}
