# Scenario 'pt' (socialzoo.scenarios); params override the generator's defaults.
name: pt
params: {}
