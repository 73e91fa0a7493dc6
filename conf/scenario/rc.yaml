# Scenario 'rc' (socialzoo.scenarios); params override the generator's defaults.
name: rc
params: {}
