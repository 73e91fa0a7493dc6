# Scenario 'ccso' (socialzoo.scenarios); params override the generator's defaults.
name: ccso
params: {}
