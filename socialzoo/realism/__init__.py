"""How human is each crowd model? Scores against real pedestrians (ETH/UCY) and calibration.

:mod:`.data` reads the trajectory files, :mod:`.protocol` predicts the recorded pedestrians
with a crowd model or a baseline, :mod:`.scores` compares predictions with the data and
:mod:`.calibration` fits model parameters (leave-one-scene-out). Command line:
``python -m socialzoo.realism evaluate|calibrate|report`` (see :mod:`.cli`).
"""
