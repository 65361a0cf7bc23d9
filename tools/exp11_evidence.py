"""Why Exp 11's planned approaches do or do not activate the reflex: Drake's ground truth on each trial.

    python tools/exp11_evidence.py RUN_DIR [--small-moves]

For each Exp 11 trial of a `reproduce` folder: how far (image, agent's units) its n_f starts from the
target, against Exp 7's closest candidate; where the true palm ends at q_f* relative to the block; whether
the final motion q_p* -> q_f* runs along the fingers in 3-D (the cosine between the palm's true motion and
the fingers' direction, the gripper's +z axis); and how far the arm really got. With --small-moves it
also re-runs Exp 11 with the small-move local Jacobian (in worker processes) and prints its outcomes.
"""
import argparse
import collections
import dataclasses
import json
from pathlib import Path

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import load_run_config
from pps_drake.sim.ground_truth import GroundTruth


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--small-moves", action="store_true")
    args = parser.parse_args()
    config = load_run_config(args.run / "config.yaml")
    graph = PPSGraph.load(args.run / "graph.npz")
    grasp = json.loads((args.run / "grasp" / "grasp.json").read_text())
    reach = json.loads((args.run / "reach" / "reach.json").read_text())
    truth = GroundTruth(config.world)
    rows = []
    for r, r7 in zip(grasp["exp11"]["records"], reach["exp7"]["trials"]):
        if r["q_f_star"] is None or not r.get("extra"):
            continue
        block = np.array(r["placement"]["red"])
        q_pre, q_final = np.array(r["extra"][0]), np.array(r["q_f_star"])
        palm_pre, palm_final = truth.palm_point(q_pre), truth.palm_point(q_final)
        tip_dir = truth.frame_point(q_final, "left_palm") - truth.frame_point(q_final, "left_gripper_base")
        tip_dir /= np.linalg.norm(tip_dir)
        motion = palm_final - palm_pre
        rows.append({"outcome": r["grasp"]["agent"], "exp7_outcome": r7["outcome"],
                     "n_f_to_target_px": float(np.linalg.norm(graph.palm_center[r["n_f"], :2]
                                                              - np.array(r["objects"][0]["center"][:2]))),
                     "exp7_n_f_to_target_px": float(np.linalg.norm(graph.palm_center[r7["n_f"], :2]
                                                                   - np.array(r7["objects"][0]["center"][:2]))),
                     "palm_to_block_m": float(np.linalg.norm(palm_final[:2] - block[:2])),
                     "palm_height_above_block_centre_m": float(palm_final[2] - block[2]),
                     "motion_along_fingers_cos": float(motion @ tip_dir / max(np.linalg.norm(motion), 1e-9)),
                     "fingers_down_cos": float(-tip_dir[2]), "motion_m": float(np.linalg.norm(motion))})
    def med(key):
        return float(np.median([row[key] for row in rows])) if rows else float("nan")
    print(f"Exp 11 trials with a pre-shape: {len(rows)}; outcomes {dict(collections.Counter(r['outcome'] for r in rows))}")
    for key in ("n_f_to_target_px", "exp7_n_f_to_target_px", "palm_to_block_m", "palm_height_above_block_centre_m", "motion_along_fingers_cos", "fingers_down_cos",
                "motion_m"):
        print(f"  median {key}: {med(key):.3f}")
    near = [row for row in rows if row["palm_to_block_m"] < 0.03]
    print(f"  q_f* puts the true palm within 3 cm of the block (horizontally) in {len(near)} trials; of those, the "
          f"final motion runs within 45 degrees of the fingers in "
          f"{sum(row['motion_along_fingers_cos'] > 0.7 for row in near)}")
    if args.small_moves:
        from pps_drake.experiments.pool import TrialPool
        from pps_drake.experiments.runner import Exp11Choice, RunnerFactory, TrialJob
        from pps_drake.experiments.sets import evaluation_placement_key
        small = dataclasses.replace(config, reach=dataclasses.replace(config.reach, jacobian_estimator="small_moves"))
        offset = grasp["exp11"]["preshape_offset"]
        jobs = [TrialJob(f"exp11/{i}", evaluation_placement_key(config.seed, i), ("red",), True,
                         Exp11Choice(reach["exp4"]["chosen"], offset)) for i in range(len(reach["exp7"]["trials"]))]
        from pps_drake.experiments.grasp_experiments import score
        outcomes = {}
        with TrialPool(RunnerFactory.of(small, graph), 0) as pool:
            pool.run(jobs, lambda job, rec: outcomes.__setitem__(job.key, score(
                rec, reach["exp2"]["learned_boundary"], config.grasp.reflex_drop_percent, "red")["agent"]))
        print(f"Exp 11 with the small-move Jacobian: {dict(collections.Counter(outcomes.values()))}")


if __name__ == "__main__":
    main()
