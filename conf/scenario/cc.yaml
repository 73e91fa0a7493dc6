# Scenario 'cc' (socialzoo.scenarios); params override the generator's defaults.
name: cc
params: {}
