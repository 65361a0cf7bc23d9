"""The paper's reported figures, typed in from Juett and Kuipers (2019) for side-by-side tables.

Source: shared/paper/peripersonal_space_paper.txt (also shared/paper/reference_results.json). Physical
Baxter robot, one run, 40 target placements per evaluation.
"""

# Section 3.3, Experiment 1 results.
EXPERIMENT_1 = {
    "nodes": 3000,
    "chain_edges": 2999,
    "chain_edges_shorter_than_mean": 1614,
    "heuristic_edges_added": 108718,
    "total_edges": 111717,
    "complete_graph_edges": 4448500,
    "complete_graph_fraction": 111717 / 4448500,
}

# Section 4.1.3 (Exp. 2), 4.2.3 (Exps. 4-6) and 4.3.3 (Exp. 7); Fig. 7 reports criterion l.
EXPERIMENT_2 = {"trajectories": 102, "iou_values": 306, "no_change": 285, "bump": 21}
EXPERIMENT_4 = {  # [bumps, trajectories] per cell
    "hand": {"mask_and_depth": [7, 11], "mask_only": [5, 51], "depth_only": [6, 79], "neither": [3, 165]},
    "palm": {"mask_and_depth": [7, 11], "mask_only": [0, 28], "depth_only": [12, 84], "neither": [2, 183]},
    "edge": {"mask_and_depth": [12, 20], "mask_only": [8, 75], "depth_only": [1, 87], "neither": [0, 124]},
    "chosen": {"mask": "palm", "cell": "mask_and_depth"},
}
EXPERIMENT_5_PLACEMENTS_WITH_CANDIDATES = 39  # "Experiment 5 results": 39 of 40 placements have a candidate
REACH_RELIABILITY = {"exp3": 0.20, "exp5": 0.525, "exp6": 0.775, "exp7": 1.00}
REACH_POLICIES = {"exp3": "random node n_f (baseline)", "exp5": "random candidate final node",
                  "exp6": "candidate closest to the target", "exp7": "closest candidate, adjusted by the local Jacobian"}

# Section 5 (Exps. 8, 11, 12): outcome fractions per trial set, 40 placements each.
GRASP_OUTCOMES = {  # grasp, weak_grasp, palmar_bump, bump, miss
    "exp8_exp3": [0.025, 0.0, 0.0, 0.175, 0.80],
    "exp8_exp5": [0.025, 0.0, 0.075, 0.425, 0.475],
    "exp8_exp6": [0.05, 0.0, 0.125, 0.60, 0.225],
    "exp8_exp7": [0.125, 0.0, 0.175, 0.70, 0.0],
    "exp11": [0.35, 0.0, 0.175, 0.45, 0.025],
    "exp12": [0.50, 0.025, 0.225, 0.20, 0.05],
}
GRASP_SET_TITLES = {"exp8_exp3": "Exp 8 (Exp 3's random nodes)", "exp8_exp5": "Exp 8 (Exp 5's random candidates)",
              "exp8_exp6": "Exp 8 (Exp 6's closest candidates)", "exp8_exp7": "Exp 8 (Exp 7's adjusted reaches)",
              "exp11": "Exp 11 (n_f across the axis, pre-shape by eq. 15)", "exp12": "Exp 12 (w2 copied from the nearest grasp)"}
EXPERIMENT_9 = "reach reliability independent of aperture; activations rise with aperture; none when the block cannot fit"
EXPERIMENT_10 = "activations highest with gripper and motion vectors parallel (C ~ 1), all perpendicular to the axis (C ~ 0)"
PRESHAPE_OFFSET_PX = 21.0  # the paper's mean final-motion length (its own robot and camera)
