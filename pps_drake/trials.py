"""Running the reach experiments in the dynamic world: the experimenter's side of Experiments 2-7.

The experimenter places the blocks (seeded, unoccluded, in view), lets the agent act, and records
Drake's ground truth (contacts, block poses) beside each trial for scoring (Fig. 7's criterion r). The
agent's side (what it perceives, which node it picks, what it learns) is `perception.py` and `reach.py`,
and it sees only its own percepts.
"""
import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator

from pps_drake.camera import camera_intrinsics
from pps_drake.config import RunConfig, config_fingerprint, dump_config
from pps_drake.errors import PpsError
from pps_drake.fileio import write_json
from pps_drake.graph import PPSGraph
from pps_drake.ground_truth import GroundTruth
from pps_drake.jacobian import jacobian_step, local_jacobian, scaled_centers
from pps_drake.models import HAND_BODIES
from pps_drake.grasp import return_intersections, with_wrist
from pps_drake.palmar import PAD_BODIES
from pps_drake.perception import (depth_range, iou, object_mask_by_hue, pack_masks, perceive_objects,
                                  unpack_masks)
from pps_drake.parallel import TrialJob, TrialPool
from pps_drake.placement import sample_unoccluded_placements
from pps_drake import reach
from pps_drake.world import build_world, follow_path

CHECKPOINT_SCHEMA = "pps_drake.reach-checkpoint/2"


@dataclass
class Plan:
    """A trajectory from home: the graph path, then configurations that are not graph nodes (`extra`:
    the eq. 13 final configuration q_f*, or the pre-shape q_p* and q_f* of eq. 15). With `replace_last`
    the extra configurations take the place of the path's last node. `w2`, if set, replaces the last
    wrist angle at every waypoint (Exp. 12)."""
    path: list[int]
    n_f: int
    extra: list = field(default_factory=list)
    replace_last: bool = False
    q_f_star: np.ndarray | None = None
    w2: float | None = None
    info: dict = field(default_factory=dict)
    target_color: str | None = "red"

    def waypoints(self, graph: PPSGraph) -> tuple[list[np.ndarray], list[int]]:
        """The configurations to visit after home, and the graph node of each (-1 for extra ones)."""
        nodes = list(self.path[1:-1] if self.replace_last else self.path[1:])
        configurations = [graph.q[n] for n in nodes] + [np.asarray(q, float) for q in self.extra]
        nodes += [-1] * len(self.extra)
        if self.w2 is not None:
            configurations = list(with_wrist(np.array(configurations).reshape(-1, 7), self.w2))
        return configurations, nodes


def agent_depth_scale(config: RunConfig, graph: PPSGraph) -> float:
    """The agent's pixels per metre of depth (reach.depth_scale) for this camera and graph."""
    return reach.depth_scale(graph, camera_intrinsics(config.world.camera)[0], config.reach.depth_scale_px_per_m)


def plan_of(graph: PPSGraph, choice) -> Plan:
    """A `Plan` from a policy's choice: a Plan, or (n_f, q_f* or None, info) for a reach to n_f."""
    if isinstance(choice, Plan):
        return choice
    n_f, q_final, info = choice
    path = graph.shortest_path(graph.home, n_f) if n_f != graph.home else [graph.home]
    if q_final is None:
        return Plan(path=path, n_f=int(n_f), info=info)
    return Plan(path=path, n_f=int(n_f), extra=[np.asarray(q_final, float)], replace_last=len(path) > 1,
                q_f_star=np.asarray(q_final, float), info=info)


class ReachWorld:
    """The dynamic world with the given blocks, in which the agent runs graph trajectories."""

    def __init__(self, config: RunConfig, graph: PPSGraph, blocks: list[str], reflex: bool = False,
                 log_commands: bool = False, meshcat=None):
        scene = dataclasses.replace(config.world.scene, blocks=list(blocks), palm_marker=False)
        self.config = dataclasses.replace(config.world, mode="dynamic", scene=scene,
                                          reflex=dataclasses.replace(config.world.reflex, enabled=reflex))
        self.frames = []
        self.world = build_world(self.config, on_percept=self.frames.append, log_commands=log_commands,
                                 meshcat=meshcat)
        self.truth = GroundTruth(self.config)
        self.simulator = Simulator(self.world.diagram)
        self.context = self.simulator.get_mutable_context()
        self.graph = graph
        self.perception = config.perception
        self.settings = config.reach
        self.scale = agent_depth_scale(config, graph)

    def place_blocks(self, rng: np.random.Generator, colors: list[str] | None = None) -> dict:
        return sample_unoccluded_placements(self.world, self.truth, rng, colors)

    def _go(self, q: np.ndarray, aperture: float = 100.0):
        """Move to one configuration and return the percept taken there."""
        self.frames.clear()
        if not follow_path(self.world, self.simulator, np.concatenate([q, [aperture]])[None]):
            raise PpsError("the agent did not reach a waypoint in time")
        return self.frames[-1]

    def plan(self, choice) -> Plan:
        return plan_of(self.graph, choice)

    def trial(self, poses: dict, choose: Callable, aperture: float = 100.0) -> dict:
        """One trajectory: perceive at home, let `choose(objects)` plan it (a `Plan`, or (n_f, q_f*, info)),
        go, and return home the way it came.

        At each waypoint the agent compares every object's mask with its initial one; an apparent change
        (IOU under `apparent_change_iou`) or arriving at the end sends it back home along the path. If home
        does not confirm the change (an occlusion), the trajectory runs again, past that waypoint. Every
        percept's aperture is kept (the Palmar reflex is sensed through it), and on the last way home the
        target's mask and depth range at each graph node (the grasp check of section 5.1.1).
        """
        graph, world = self.graph, self.world
        home_q = graph.q[graph.home]
        world.reset(self.context, home_q, aperture, poses)
        self.context.SetTime(0.0)
        self.simulator.Initialize()
        start = self._go(home_q, aperture)
        objects = perceive_objects(start.rgb, start.depth, graph.self_model, self.perception)
        hues = [o.hue for o in objects]
        initial = [o.mask for o in objects]
        plan = self.plan(choose(objects))
        waypoints, nodes = plan.waypoints(graph)
        last = len(waypoints)
        skip, occlusions = 0, 0
        apertures = [float(start.q[7])]
        while True:
            stop, triggered = last, None
            for k, q in enumerate(waypoints, start=1):
                percept = self._go(q, aperture)
                apertures.append(float(percept.q[7]))
                if k <= skip:
                    continue
                current = [object_mask_by_hue(percept.rgb, graph.self_model, h, self.perception) for h in hues]
                if any(iou(a, b) < self.settings.apparent_change_iou for a, b in zip(initial, current)):
                    stop, triggered = k, k
                    break
            back = list(zip(waypoints, nodes))[:max(stop - 1, 0)][::-1]  # the way it came
            back.append((home_q, graph.home))
            way_home = []
            for q, n in back:
                final_percept = self._go(q, aperture)
                apertures.append(float(final_percept.q[7]))
                if n >= 0 and hues:
                    way_home.append((n, final_percept, self._held_truth(plan.target_color)))
            final = [object_mask_by_hue(final_percept.rgb, graph.self_model, h, self.perception) for h in hues]
            ious = [iou(a, b) for a, b in zip(initial, final)]
            confirmed = any(v < self.settings.apparent_change_iou for v in ious)
            if triggered is not None and triggered < last and not confirmed and occlusions < last:
                occlusions += 1
                skip = triggered
                continue
            break
        reflex_truth = bool(world.port("reflex_active").Eval(self.context)[0] > 0.5)  # the latch holds to the end
        record = self._record(poses, objects, plan, last, stop, triggered, occlusions, ious)
        record["apertures"] = apertures
        record["commanded_aperture"] = float(aperture)
        record["reflex_active_truth"] = reflex_truth
        record["return_nodes"] = [n for n, _, _ in way_home]
        if hues:  # the first object is the target
            masks = np.array([object_mask_by_hue(p.rgb, graph.self_model, hues[0], self.perception)
                              for _, p, _ in way_home])
            ranges = np.array([depth_range(m, p.depth) for m, (_, p, _) in zip(masks, way_home)])
            meets = return_intersections(graph, record["return_nodes"], masks, ranges) if len(way_home) else []
            record["return_hand_meets"] = [bool(v) for v in meets]
            record["return_held_truth"] = [h for _, _, h in way_home]
        return record

    def _held_truth(self, color: str | None) -> bool:
        """Ground truth: both finger pads touch the block now (scoring only)."""
        if color is None:
            return False
        monitor = self.world.contact_monitor
        touching = monitor.touching(monitor.GetMyContextFromRoot(self.context)).get(color, set())
        return set(PAD_BODIES) <= touching

    def _record(self, poses, objects, plan, last, stop, triggered, occlusions, ious) -> dict:
        monitor = self.world.contact_monitor
        log = monitor.log(monitor.GetMyContextFromRoot(self.context))
        after = self.world.block_poses(self.context)
        truth = {}
        for color, before in poses.items():
            moved_m = float(np.linalg.norm(after[color].translation() - before.translation()))
            tilt = float(np.degrees(np.arccos(np.clip(after[color].rotation().matrix()[2, 2], -1.0, 1.0))))
            truth[color] = {"robot_contact": bool(log.touched_by.get(color)),
                            "hand_contact": log.hand_touched(color, HAND_BODIES),
                            "touched_by": sorted(log.touched_by.get(color, set())), "moved_m": moved_m,
                            "tilt_deg": tilt,
                            "moved": moved_m > self.settings.moved_threshold_m or tilt > 5.0}
        path = plan.path
        return {"placement": {c: X.translation().tolist() for c, X in poses.items()},
                "placement_yaw": {c: float(RollPitchYaw(X.rotation()).yaw_angle()) for c, X in poses.items()},
                "path": path, "n_f": plan.n_f,
                "q_f_star": None if plan.q_f_star is None else np.asarray(plan.q_f_star).tolist(),
                "extra": [np.asarray(q).tolist() for q in plan.extra], "replace_last": plan.replace_last,
                "w2": plan.w2, "info": plan.info,
                "n_waypoints": last, "executed_path": path[: stop + 1], "stop_index": stop,
                "change_seen_at": triggered, "occlusion_reruns": occlusions,
                "object_hues": [o.hue for o in objects], "ious": ious,
                "object_masks": [pack_masks(o.mask[None])[0].tolist() for o in objects],
                "objects": [{"mask_pixels": int(o.mask.sum()), "depth_range": o.depth_range.tolist(),
                             "center": o.center.tolist(), "axis": o.axis.tolist()} for o in objects],
                "ground_truth": truth, "sim_time": self.context.get_time()}


# ---- the experiments --------------------------------------------------------------------------------------
def exp2_observations(graph: PPSGraph, trajectories: list[dict], boundary: float, scale: float) -> list[dict]:
    """Per trajectory and object: the intersection cells of the final percepts, the centre distances,
    and whether the IOU fell in the bump cluster (the data of Exp. 4 and Fig. 5)."""
    out = []
    centers = scaled_centers(graph.palm_center, scale)
    for t in trajectories:
        final = t["executed_path"][-1]
        for k, value in enumerate(t["ious"]):
            target = t["objects"][k]
            mask = unpack_masks(np.array(t["object_masks"][k], np.uint8), graph.image_shape)[0]
            target_center = scaled_centers(np.array(target["center"]), scale)
            distances = {f: (float(d[0]) if np.isfinite(d[0]) else None)
                         for f, d in reach.feature_distances(centers[final], target_center).items()}
            out.append({"cells": reach.intersection_cells(graph, t["executed_path"], mask, target["depth_range"]),
                        "distances": distances, "bump": bool(value < boundary)})
    return out


class JacobianSource:
    """J-hat(n) by the configured estimator: "paper" (eq. 12, from the graph) or "small_moves" (a prober in
    its own kinematic world with the marker: the probes the agent makes while building the graph, made
    here for just the nodes it needs; probing is deterministic)."""

    def __init__(self, config: RunConfig, graph: PPSGraph):
        self.config, self.graph = config, graph
        self.scale = agent_depth_scale(config, graph)
        self._prober = None
        self.lower, self.upper = np.array(graph.meta["joint_lower"]), np.array(graph.meta["joint_upper"])

    def __call__(self, n: int) -> np.ndarray | None:
        settings = self.config.reach
        if settings.jacobian_estimator == "paper":
            return local_jacobian(self.graph, n, self.scale)
        if self._prober is None:
            from pps_drake.probe import SmallMoveProber
            self._prober = SmallMoveProber(self.config, self.graph.self_model, self.scale)
        jacobian = self._prober.jacobian(self.graph.q[n], settings.probe_delta)
        return jacobian if np.isfinite(jacobian).all() else None

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Within the joint limits the agent saw while babbling."""
        return np.clip(q, self.lower, self.upper)


class ReachPolicy:
    """The reach policies of Exps 3, 5, 6 and 7, choosing n_f (and q_f*) from the target seen at home."""

    def __init__(self, config: RunConfig, graph: PPSGraph, name: str, prop: dict, feature: str):
        self.graph, self.name, self.prop, self.feature = graph, name, prop, feature
        self.estimator = config.reach.jacobian_estimator
        self.jacobians = JacobianSource(config, graph)
        self.centers = scaled_centers(graph.palm_center, self.jacobians.scale)

    def __call__(self, objects, rng: np.random.Generator):
        graph, name = self.graph, self.name
        if name == "exp3" or not objects:
            return int(rng.integers(graph.n_nodes)), None, {"policy": "random node"}
        target = objects[0]
        candidates = reach.candidate_final_nodes(graph, target.mask, target.depth_range, self.prop)
        if len(candidates) == 0:
            return int(rng.integers(graph.n_nodes)), None, {"policy": "no candidates: random node"}
        if name == "exp5":
            return int(rng.choice(candidates)), None, {"policy": "random candidate", "candidates": len(candidates)}
        goal = scaled_centers(target.center, self.jacobians.scale)
        distance = reach.feature_distances(self.centers[candidates], goal)[self.feature]
        distance = np.where(np.isfinite(distance), distance, np.inf)
        n_f = int(candidates[int(np.argmin(distance))])
        info = {"policy": f"closest candidate by {self.feature}", "candidates": len(candidates),
                "distance": float(np.min(distance))}
        if name == "exp6":
            return n_f, None, info
        jacobian = self.jacobians(n_f)
        if jacobian is None:
            return n_f, None, {**info, "jacobian": f"{self.estimator}: undetermined"}
        q_star = jacobian_step(graph.q[n_f], self.centers[n_f], goal, jacobian)
        return n_f, self.jacobians.clip(q_star), {**info, "jacobian": f"eq. 13 step ({self.estimator})"}


class ReachExperiments:
    """Experiments 2-7 in order, each trial checkpointed in DIR/reach.checkpoint.json."""

    def __init__(self, config: RunConfig, graph: PPSGraph, out_dir: str | Path,
                 progress: Callable[[str, int, int], None] | None = None, workers: int = 1):
        self.config, self.graph, self.out = config, graph, Path(out_dir)
        self.workers = workers
        self.settings = config.reach
        self.progress = progress or (lambda *a: None)
        self.checkpoint = self.out / "reach.checkpoint.json"
        self.fingerprint = config_fingerprint(config, "world", "perception", "reach") + f"graph nodes {graph.n_nodes} edges {len(graph.edges)} " \
                                                 f"q-sum {graph.q.sum():.12g}"
        # Exp 2 is a sequence; the evaluations are keyed by placement (they finish in any order).
        self.records = {"exp2": [], "exp3": {}, "exp5": {}, "exp6": {}, "exp7": {}}
        if self.checkpoint.exists():
            saved = json.loads(self.checkpoint.read_text())
            if saved.get("schema") != CHECKPOINT_SCHEMA or saved.get("fingerprint") != self.fingerprint:
                raise PpsError(f"checkpoint {self.checkpoint} belongs to another run (config, seed or graph); "
                               "delete it to start over")
            self.records = saved["records"]

    def _save(self) -> None:
        write_json(self.checkpoint, {"schema": CHECKPOINT_SCHEMA, "fingerprint": self.fingerprint,
                                     "records": self.records})

    def _rng(self, *key) -> np.random.Generator:
        return np.random.default_rng([self.config.seed, *key])

    def run(self) -> dict:
        with TrialPool(self.config, self.graph, self.workers) as pool:
            return self._run(pool)

    def _run(self, pool: TrialPool) -> dict:
        graph, s, seed = self.graph, self.settings, self.config.seed
        # Exp 2: explore with three blocks until the unusual outcome has enough examples. With several
        # workers the next trajectories run ahead; those past the stopping point are dropped, unread.
        records = self.records["exp2"]
        clusters = reach.cluster_ious([v for r in records for v in r["ious"]])
        ahead: dict[int, object] = {}
        while not reach.exploration_done(clusters, s.exp2_min_bumps) and len(records) < s.exp2_max_trajectories:
            t = len(records)
            for u in range(t, min(t + pool.workers, s.exp2_max_trajectories)):
                if u not in ahead:
                    n_f = int(self._rng(2, u, 1).integers(graph.n_nodes))
                    plan = plan_of(graph, (n_f, None, {"policy": "random node"}))
                    ahead[u] = pool.submit(TrialJob(f"exp2/{u}", (seed, 2, u, 0), tuple(s.exp2_blocks), False,
                                                    ("plan", plan)))
            records.append(ahead.pop(t).result())
            self._save()
            clusters = reach.cluster_ious([v for r in records for v in r["ious"]])
            self.progress("exp2", len(records), s.exp2_max_trajectories)
        for future in ahead.values():
            future.cancel()
        # The learned boundary only where the clusters stand apart; else the agent's innate apparent-change level.
        boundary = clusters["boundary"] if clusters["separated"] else s.apparent_change_iou
        scale = agent_depth_scale(self.config, graph)
        observations = exp2_observations(graph, records, boundary, scale)
        tables = reach.intersection_tables(observations)
        prop = reach.choose_property(tables)
        fig5 = reach.distance_table(observations, s.distance_thresholds)
        feature = reach.choose_feature(fig5)
        # Exps 3, 5, 6, 7: the same single-block placements, every trial independent of the others.
        names = ("exp3", "exp5", "exp6", "exp7")
        jobs = [TrialJob(f"{name}/{i}", (seed, 1, i), (s.target_block,), False,
                         ("reach", name, prop, feature, (seed, int(name[3:]), i)))
                for name in names for i in range(s.trials) if str(i) not in self.records[name]]

        def done(job: TrialJob, record: dict) -> None:
            name, i = job.key.split("/")
            record["outcome"] = self._score(record, boundary, s.target_block)
            self.records[name][i] = record
            self._save()
            self.progress(name, len(self.records[name]), s.trials)
        pool.run(jobs, done)
        results = {}
        for name in names:
            trials = [self.records[name][str(i)] for i in range(s.trials)]
            results[name] = {"reliability": reach.reliability(trials), "trials": trials}
        exp2 = self.records["exp2"]
        return {
            "exp2": {"trajectories": len(exp2), "iou_values": [v for r in exp2 for v in r["ious"]],
                     "cluster_sizes": {"bump": clusters["sizes"][0], "no_change": clusters["sizes"][1]},
                     "centroids": clusters["centroids"], "learned_boundary": boundary,
                     "separated": clusters["separated"], "records": exp2},
            "exp4": {"tables": tables, "chosen": prop},
            "fig5": {"thresholds": list(s.distance_thresholds), "table": fig5, "chosen_feature": feature},
            "depth_scale_px_per_m": scale,
            **results,
        }

    def _score(self, record: dict, boundary: float, color: str) -> dict:
        """Fig. 7: l a bump seen at the final node, m a bump seen at all, r a real contact that moved it."""
        observed = bool(record["ious"]) and record["ious"][0] < boundary
        truth = record["ground_truth"][color]
        return {"l": observed and record["change_seen_at"] == record["n_waypoints"], "m": observed,
                "r": truth["robot_contact"] and truth["moved"]}


def reach_markdown(results: dict) -> str:
    """The reach results beside the paper's (values typed in from the paper, see pps_drake/paper.py)."""
    from pps_drake.report import exp2_table, exp4_tables, reliability_table
    e2, chosen = results["exp2"], results["exp4"]["chosen"]
    lines = ["# Reach: Experiments 2-7, ours beside the paper's (Juett and Kuipers 2019, section 4)", ""]
    lines += exp2_table(e2["trajectories"], len(e2["iou_values"]), e2["cluster_sizes"], e2["learned_boundary"])
    lines += ["Experiment 4: P(bump | intersections) as bumps/trials, ours (paper).", ""]
    lines += exp4_tables(results["exp4"]["tables"])
    lines += [f"Chosen property: {chosen['mask']}, {chosen['cell']} (paper: palm, mask_and_depth). "
              f"Chosen distance (Fig. 5): {results['fig5']['chosen_feature']} (paper: f_c). "
              f"Depth scale: {results['depth_scale_px_per_m']:.1f} px per metre.", ""]
    lines += reliability_table({name: results[name]["reliability"] for name in ("exp3", "exp5", "exp6", "exp7")})
    return "\n".join(lines)


def write_reach_outputs(results: dict, out_dir: str | Path, config: RunConfig) -> None:
    from pps_drake.fileio import write_atomic
    from pps_drake.figures import figure_5, figure_7
    from pps_drake.paper import REACH_RELIABILITY
    out = Path(out_dir)
    slim = json.loads(json.dumps(results, default=lambda v: v.tolist() if hasattr(v, "tolist") else v.item()))
    for key in ("exp2", "exp3", "exp5", "exp6", "exp7"):
        for record in slim[key].get("records", slim[key].get("trials", [])):
            record.pop("object_masks", None)
    write_json(out / "reach.json", slim)
    write_atomic(out / "reach.md", reach_markdown(results))
    write_atomic(out / "config.yaml", dump_config(config))
    figure_5(results["fig5"], out / "fig5.png")
    figure_7(results, REACH_RELIABILITY, out / "fig7.png")
