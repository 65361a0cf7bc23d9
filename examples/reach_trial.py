"""Run one reach trial in the dynamic world and save the agent's last percept (home again, after the reach).

The agent perceives the block at home, picks the candidate final node closest to it (Exp 6's policy,
with the palm mask-and-depth property), goes there along the graph and comes back; Drake's ground truth
says whether the hand really touched and moved the block.

    python examples/reach_trial.py --graph runs/examples/graph.npz --out runs/examples/reach.png
"""
import argparse

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import JacobianSource, ReachPolicy
from pps_drake.analysis.study import run_config_of
from pps_drake.experiments.trial_world import TrialWorld, agent_depth_scale
from pps_drake.fileio import write_png


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--seed", type=int, default=0, help="seed of the block's placement")
    parser.add_argument("--out", default="runs/examples/reach.png")
    args = parser.parse_args()
    graph = PPSGraph.load(args.graph)
    config = run_config_of(graph)
    world = TrialWorld(config, graph, ["red"])  # the dynamic world with one block, the palm marker off
    poses = world.place_blocks(np.random.default_rng(args.seed))  # the experimenter places the block
    jacobians = JacobianSource(graph, agent_depth_scale(config, graph), config.reach)
    policy = ReachPolicy(jacobians, "exp6", {"mask": "palm", "cell": "mask_and_depth"}, "f_c")
    record = world.trial(poses, lambda objects: policy(objects, np.random.default_rng(args.seed)))
    write_png(args.out, world.frames[-1].rgb)  # the last percept: home again, after the trial
    truth = record.ground_truth["red"]
    print(f"path {record.path} ({record.info['policy']}); IOU of the block's mask after the trial "
          f"{record.ious[0]:.2f}; ground truth: contact {truth['robot_contact']}, moved {truth['moved_m'] * 100:.1f} cm")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
