"""The analysis layer: what the agent learned, checked against Drake's ground truth.

Installed as `pps_drake.analysis` (the repository keeps it at the top level, beside the package). It
reads saved graphs and results and asks Drake (`pps_drake.sim.ground_truth`); the agent never imports it.
"""
