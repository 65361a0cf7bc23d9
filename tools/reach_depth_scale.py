"""The effect of the agent's depth scale on choosing n_f and on the eq. 13 step (Exps. 6 and 7).

    python tools/reach_depth_scale.py runs/graph.npz runs/reach

For each evaluation placement of a finished `pps-drake reach` run (its checkpoint holds the agent's own
target percepts), the closest candidate final node is chosen with the centre distance f_c computed with
d in pixel-equivalent units (the run's scale) and with (u, v) alone; then the eq. 13 step is taken from
it. Each is scored by Drake's kinematics: how far the palm is from the block's true centre (ground truth,
for this comparison only).
"""
import json
import sys
from pathlib import Path

import numpy as np

from pps_drake.agent import reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import jacobian_step, local_jacobian, scaled_centers
from pps_drake.agent.perception import unpack_masks
from pps_drake.config import RunConfig
from pps_drake.experiments.checkpoint import read_trial_records
from pps_drake.sim.ground_truth import GroundTruth


def main(graph_path, reach_dir):
    graph = PPSGraph.load(graph_path)
    results = json.loads((Path(reach_dir) / "reach.json").read_text())
    saved = read_trial_records(Path(reach_dir) / "reach.checkpoint.jsonl")
    records = [saved[key] for key in sorted(saved, key=lambda k: int(k.split("/")[1])) if key.startswith("exp6/")]
    truth = GroundTruth(RunConfig().world)
    prop, auto = results["exp4"]["chosen"], results["depth_scale_px_per_m"]
    rows = {"pixel-equivalent d": [], "(u, v) only": []}
    for r in records:
        target = r["objects"][0]
        mask = unpack_masks(np.array(r["object_masks"][0], np.uint8), graph.image_shape)[0]
        block = np.array(next(iter(r["placement"].values())))
        candidates = reach.candidate_final_nodes(graph, mask, target["depth_range"], prop)
        if len(candidates) == 0:
            continue
        for name, scale in (("pixel-equivalent d", auto), ("(u, v) only", 0.0)):
            centers = scaled_centers(graph.palm_center, scale)
            goal = scaled_centers(np.array(target["center"]), scale)
            d = reach.feature_distances(centers[candidates], goal)["f_c"]
            n_f = int(candidates[np.nanargmin(np.where(np.isfinite(d), d, np.inf))])
            node_error = np.linalg.norm(truth.palm_point(graph.q[n_f]) - block)
            jac = local_jacobian(graph, n_f, max(scale, 1e-6))
            step_error = node_error
            if jac is not None:
                q = jacobian_step(graph.q[n_f], centers[n_f], goal, jac)
                step_error = np.linalg.norm(truth.palm_point(q) - block)
            camera_axis = truth.X_WC.rotation().matrix()[:, 2]
            depth_error = abs(np.dot(truth.palm_point(graph.q[n_f]) - block, camera_axis))
            rows[name].append((node_error, depth_error, step_error))
    for name, values in rows.items():
        v = np.array(values)
        print(f"{name:20s} placements {len(v)}: palm-block distance at n_f median {100 * np.median(v[:, 0]):.1f} cm "
              f"(along the view {100 * np.median(v[:, 1]):.1f} cm); after the eq. 13 step {100 * np.median(v[:, 2]):.1f} cm; "
              f"step helped in {np.mean(v[:, 2] < v[:, 0]):.0%}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
