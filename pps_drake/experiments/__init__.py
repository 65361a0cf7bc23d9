"""The experimenter: seeded block placements, the trial world and its records, Experiment 1's babbling,
the reach (2-7) and grasp (8-12) experiments, a generic pool of worker processes with the trial runner
it is given, and the checkpoints that let every long run resume. Scores with Drake's ground truth."""
