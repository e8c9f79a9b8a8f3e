"""Scenes (a frozen record of what to solve) and the model-choosing ``solve``."""
