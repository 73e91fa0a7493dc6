# Scenario 'pet' (socialzoo.scenarios); params override the generator's defaults.
name: pet
params: {}
