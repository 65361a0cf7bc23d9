"""The analysis layer: what the agent learned, checked against Drake's ground truth.

It reads saved graphs and results and asks Drake (`pps_drake.ground_truth`); the agent never imports it.
"""
