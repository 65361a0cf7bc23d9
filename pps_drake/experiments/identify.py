"""The paper's unreported set-up as an identification problem: the held-in statistics of a candidate set-up.

A set-up is a RunConfig (the camera, the table, the blocks, the depth sensor's range, the node count). For
each, `held_in_statistics` computes the figures the identification may use, and only those (the rest of
the paper's figures are predictions, never fitted):

- Exp 1: the chain edges shorter than mu_e and the mu_e edges, from babbling the graph (kinematic, as
  `pps-drake babble` does);
- Exp 2: the trajectories per 21 bumps (21 T / (bumps + 1/2), finite with no bump). Exp 2's own trajectories (the same rng keys: the random final
  node, the three blocks' placement) are followed kinematically along their straight joint-space
  segments, and a block counts as bumped where any robot geometry enters it (Drake's signed distances).
  No dynamics: this ignores the agent's early return and a toppled block's later contacts, so it is an
  estimate of the bump rate from geometry alone;
- Exp 4: the mask-meet and depth-meet rates of the palm, hand and swept-edge percepts, over Exp 2's
  observations (one per trajectory and block): the final node's stored mask (or depth range) against
  the block's, as the agent perceives it at home;
- Exp 5: the evaluation placements (Exps 3-7's rng keys) whose home percept gives a non-empty candidate
  set for the paper's chosen property (palm mask and depth, eq. 11).

The distance of a set-up to the paper is the root mean square of the statistics' log ratios to the paper's
(`distance`), each count smoothed by a half so that a zero is finite.
"""
from __future__ import annotations

import numpy as np

from pps_drake.agent import reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.perception import perceive_objects
from pps_drake.config import RunConfig
from pps_drake.experiments.reach_experiments import exp2_trajectory
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.report import paper
from pps_drake.sim.models import robot_joints

EXP2_TRAJECTORIES = 102  # the paper's: 306 observations of three blocks
EXP5_PROPERTY = {"mask": "palm", "cell": "mask_and_depth"}  # the paper's choice in Exp 4 (eq. 11)
MEETS = {"mask": ("mask_and_depth", "mask_only"), "depth": ("mask_and_depth", "depth_only")}
SEGMENT_STEP = 0.02  # rad: the joint-space segments are checked at most this far apart (max over joints)


def paper_statistics() -> dict:
    """The paper's held-in figures: {name: (count, out of)}, `out of` None for a plain count."""
    stats = {"exp1.chain_edges_shorter_than_mean": (paper.EXPERIMENT_1["chain_edges_shorter_than_mean"], None),
             "exp1.mu_e_edges": (paper.EXPERIMENT_1["heuristic_edges_added"], None),
             "exp2.trajectories_per_21_bumps": (paper.EXPERIMENT_2["trajectories"], None)}
    for kind in reach.MASK_KINDS:
        table = paper.EXPERIMENT_4[kind]
        total = sum(n for _, n in table.values())
        for meet, cells in MEETS.items():
            stats[f"exp4.{kind}.{meet}"] = (sum(table[c][1] for c in cells), total)
    stats["exp5.placements_with_candidates"] = (paper.EXPERIMENT_5_PLACEMENTS_WITH_CANDIDATES, 40)
    return stats


class BumpGeometry:
    """Which blocks a kinematic arm would enter along a joint-space path (Drake's signed distances)."""

    def __init__(self, world: TrialWorld):
        w = world.world
        self.world = w
        self.context = w.diagram.CreateDefaultContext()
        self.plant_context = w.plant.GetMyMutableContextFromRoot(self.context)
        self.scene_context = w.scene_graph.GetMyContextFromRoot(self.context)
        plant, models = w.plant, w.models
        self.robot = {g for b in plant.GetBodyIndices(models.robot) for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
        self.block_of = {g: color for color, m in models.blocks.items() for b in plant.GetBodyIndices(m)
                         for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))}
        self.arm = robot_joints(plant, models.robot)[:7]

    def touched(self, poses: dict, waypoints: np.ndarray, home_q: np.ndarray, aperture: float) -> set[str]:
        """The colours of the blocks that the robot enters on the way from home through `waypoints` (k, 7)."""
        self.world.reset(self.context, home_q, aperture, poses)
        query_port = self.world.scene_graph.get_query_output_port()
        touched: set[str] = set()
        q_from = np.asarray(home_q, float)
        for q_to in np.asarray(waypoints, float):
            samples = max(1, int(np.ceil(np.abs(q_to - q_from).max() / SEGMENT_STEP)))
            for s in np.linspace(0.0, 1.0, samples + 1)[1:]:
                for joint, value in zip(self.arm, q_from + s * (q_to - q_from)):
                    joint.set_angle(self.plant_context, value)
                query = query_port.Eval(self.scene_context)
                for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.0):
                    a, b = pair.id_A, pair.id_B
                    if a in self.robot and b in self.block_of:
                        touched.add(self.block_of[b])
                    elif b in self.robot and a in self.block_of:
                        touched.add(self.block_of[a])
            q_from = q_to
        return touched


def home_objects(world: TrialWorld, graph: PPSGraph, config: RunConfig, poses: dict) -> list:
    """The agent's objects in its home percept with the blocks at `poses` (rendered, no dynamics)."""
    w = world.world
    w.reset(world.context, graph.q[graph.home], config.world.home_aperture, poses)
    rgb = np.array(w.port("color_image").Eval(world.context).data[:, :, :3])
    depth = np.array(w.port("depth_image").Eval(world.context).data[:, :, 0])
    return perceive_objects(rgb, depth, graph.self_model, config.perception)


def held_in_statistics(config: RunConfig, graph: PPSGraph, trajectories: int = EXP2_TRAJECTORIES,
                       placements: int | None = None) -> dict:
    """The held-in statistics of a set-up, on its babbled graph: {name: (count, out of)} as `paper_statistics`,
    and `details` (the counts behind them)."""
    summary = graph.summary()
    seed, s = config.seed, config.reach
    placements = s.trials if placements is None else placements
    stats = {"exp1.chain_edges_shorter_than_mean": (summary["chain_edges_shorter_than_mean"], None),
             "exp1.mu_e_edges": (summary["heuristic_edges_added"], None)}
    # Exp 2's trajectories, as the experimenter seeds them (reach_experiments.py), followed kinematically.
    world = TrialWorld(config, graph, list(s.exp2_blocks))
    geometry = BumpGeometry(world)
    home_q = graph.q[graph.home]
    bumps, observations = 0, []
    for u in range(trajectories):
        placement_key, plan = exp2_trajectory(graph, seed, u)
        poses = world.place_blocks_by_key(placement_key)
        waypoints, _ = plan.waypoints(graph)
        bumps += len(geometry.touched(poses, np.asarray(waypoints)[:, :7], home_q, config.world.home_aperture))
        for target in home_objects(world, graph, config, poses):
            observations.append(reach.intersection_cells(graph, plan.path, target.mask, target.depth_range))
    stats["exp2.trajectories_per_21_bumps"] = (21.0 * trajectories / (bumps + 0.5), None)  # finite with no bump
    for kind in reach.MASK_KINDS:
        for meet, cells in MEETS.items():
            stats[f"exp4.{kind}.{meet}"] = (sum(o[kind] in cells for o in observations), len(observations))
    # Exp 5: the evaluation placements' home percepts, and the paper's property.
    single = TrialWorld(config, graph, [s.target_block])
    with_candidates = 0
    for i in range(placements):
        objects = home_objects(single, graph, config, single.place_blocks_by_key(evaluation_placement_key(seed, i)))
        if objects and len(reach.candidate_final_nodes(graph, objects[0].mask, objects[0].depth_range, EXP5_PROPERTY)):
            with_candidates += 1
    stats["exp5.placements_with_candidates"] = (with_candidates, placements)
    return {"statistics": {k: list(v) for k, v in stats.items()},
            "details": {"exp2_bumps": bumps, "exp2_trajectories": trajectories, "exp2_observations": len(observations),
                        "nodes": graph.n_nodes, "mean_chain_edge_length": summary["mean_chain_edge_length"],
                        # not a statistic of the paper's: whether the agent sees its hand at home (the home pose
                        # was chosen for the hand-picked camera), reported beside the distance
                        "home_palm_seen": bool(np.isfinite(graph.palm_center[graph.home]).all())}}


def log_ratio(ours: tuple, paper: tuple) -> float:
    """log(ours / paper) of a count or a rate, each count smoothed by a half."""
    (k, n), (pk, pn) = ours, paper
    if n is None:
        return float(np.log((float(k) + 0.5) / (float(pk) + 0.5)))
    return float(np.log(((k + 0.5) / (n + 1.0)) / ((pk + 0.5) / (pn + 1.0))))


def distance(statistics: dict, reference: dict | None = None) -> float:
    """Root mean square of the log ratios to the paper's held-in statistics (0: the paper's figures)."""
    reference = paper_statistics() if reference is None else reference
    ratios = [log_ratio(tuple(statistics[k]), reference[k]) for k in reference]
    return float(np.sqrt(np.mean(np.square(ratios))))
