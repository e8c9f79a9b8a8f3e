"""Pipelines over many runs: pressure sweeps, the transition pressure, the paper's
figures and the main job (``demo``)."""
