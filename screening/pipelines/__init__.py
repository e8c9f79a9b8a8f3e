"""Pipelines over many runs.

``sweep``
    Resumable pressure sweeps (a subpackage: spec, executor, task, results, run).
``transition``
    The transition pressure P_c from κ against ln(1/P).
``figures``
    The paper's figures.
``demo``
    The main job: a live small system, the shipped large runs and the measured sweep.
"""
