"""socialzoo: social robot navigation among simulated crowds (ORCA, SFM, HSFM)."""

__version__ = "0.1.0"
