"""The agent: everything it senses, learns and decides, from its own senses only.

It imports nothing from the rest of pps_drake but the core (`config`, `errors`, `fileio`); the world,
Drake's ground truth, the experimenter and the analysis stay outside (tests/test_architecture.py).

- `system`: the agent's LeafSystem, which follows a joint-space path and takes percepts at its nodes;
- `perception`: images in; self colours, palm and hand masks, depth ranges, centres, objects, IOU;
- `graph`: the PPS graph (Experiment 1's product) and its file;
- `jacobian`: the local Jacobian (eq. 12), its small-move form, and the eq. 13 step;
- `reach`, `grasp`: what Experiments 2-7 and 8-12 learn, on arrays;
- `policies`: the plans the agent chooses from what it sees and has learned.
"""
