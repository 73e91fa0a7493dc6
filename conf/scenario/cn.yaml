# Scenario 'cn' (socialzoo.scenarios); params override the generator's defaults.
name: cn
params: {}
