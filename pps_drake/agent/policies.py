"""The agent's policies: from the target it sees at home, the trajectory it will follow (a `Plan`).

Plain Python on the agent's own data (its graph, percepts and what it learned); the experimenter runs
the chosen plan in the world. The local Jacobian comes from a `JacobianSource`: eq. 12 on the graph, or
the agent's small moves off the graph, made for it by whoever owns a world (`make_prober`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pps_drake.agent import grasp, reach
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.jacobian import jacobian_step, local_jacobian, scaled_centers
from pps_drake.config import ReachSettings


@dataclass
class Plan:
    """A trajectory from home: the graph path, then configurations that are not graph nodes (`extra`:
    the eq. 13 final configuration q_f*, or the pre-shape q_p* and q_f* of eq. 15). With `replace_last`
    the extra configurations take the place of the path's last node. `w2`, if set, replaces the last
    wrist angle at every waypoint (Exp. 12). After waypoint `watch_until` (1-based, if set) the agent
    expects its hand at the target and no longer turns back at an apparent change; with `stop_at_reflex`
    (a drop in %) it turns back once it senses its hand closing unbidden (Exp. 13's final motion). With
    `past_own_hand` an apparent change is judged only on the pixels its own hand does not cover then
    (Exp. 13: its hand in front of the target is no change of the target). With `carry_path` (graph nodes
    to home), a hand that closed unbidden after waypoint `watch_until` goes home through the `carry`
    configurations and then those nodes, not the way it came (Exp. 13's lift and carry), each joint at up to
    its own speed in `carry_joint_speeds` (rad/s) if set, else all at the agent's. With `hold_at_home_s`,
    a hand that closed unbidden holds still that long at home before the last look there (Exp. 13: a block
    slipping from the hand as it arrives has fallen by then, and the fingers have shut on nothing). With
    `prompt_moves`, each move starts as soon as the agent has taken its percept at the last one, not when
    the world next looks whether it is done (Exp. 13: the arm waits for nothing, as on the robot)."""
    path: list[int]
    n_f: int
    extra: list = field(default_factory=list)
    replace_last: bool = False
    q_f_star: np.ndarray | None = None
    w2: float | None = None
    info: dict = field(default_factory=dict)
    target_color: str | None = "red"
    watch_until: int | None = None
    stop_at_reflex: float | None = None
    past_own_hand: bool = False
    carry: list = field(default_factory=list)
    carry_path: list[int] = field(default_factory=list)
    carry_joint_speeds: tuple | None = None
    hold_at_home_s: float | None = None
    prompt_moves: bool = False

    def waypoints(self, graph: PPSGraph) -> tuple[list[np.ndarray], list[int]]:
        """The configurations to visit after home, and the graph node of each (-1 for extra ones)."""
        nodes = list(self.path[1:-1] if self.replace_last else self.path[1:])
        configurations = [graph.q[n] for n in nodes] + [np.asarray(q, float) for q in self.extra]
        nodes += [-1] * len(self.extra)
        if self.w2 is not None:
            configurations = list(grasp.with_wrist(np.array(configurations).reshape(-1, 7), self.w2))
        return configurations, nodes

    def carry_waypoints(self, graph: PPSGraph) -> list[tuple[np.ndarray, int]]:
        """The way home with something in the hand: (configuration, graph node or -1), home last and as
        stored; w2, if set, held until then."""
        nodes = [int(n) for n in self.carry_path if n != graph.home]
        configurations = [np.asarray(q, float) for q in self.carry] + [graph.q[n] for n in nodes]
        if self.w2 is not None and configurations:
            configurations = list(grasp.with_wrist(np.array(configurations).reshape(-1, 7), self.w2))
        return list(zip(configurations, [-1] * len(self.carry) + nodes)) + [(graph.q[graph.home], graph.home)]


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


def replay_plan(record: dict) -> Plan:
    """The plan a saved trial followed, to repeat it, its w2 included (Exp 8 repeats the reach trials;
    Exp 12 repeats Exp 11's and sets another w2). Reach results written before plans were recorded give
    only q_f*, which then takes the place of n_f, as it did in the trial."""
    path = [int(n) for n in record["path"]]
    q_final = None if record.get("q_f_star") is None else np.asarray(record["q_f_star"], float)
    if "extra" in record:
        extra, replace_last = [np.asarray(q, float) for q in record["extra"]], bool(record["replace_last"])
    else:
        extra, replace_last = ([] if q_final is None else [q_final]), q_final is not None and len(path) > 1
    return Plan(path=path, n_f=int(record["n_f"]), extra=extra, replace_last=replace_last, q_f_star=q_final,
                w2=record.get("w2"), info=dict(record.get("info", {})), watch_until=record.get("watch_until"),
                stop_at_reflex=record.get("stop_at_reflex"), past_own_hand=bool(record.get("past_own_hand", False)),
                carry=[np.asarray(q, float) for q in record.get("carry", [])],
                carry_path=[int(n) for n in record.get("carry_path", [])],
                carry_joint_speeds=(None if record.get("carry_joint_speeds") is None
                                    else tuple(float(v) for v in record["carry_joint_speeds"])),
                hold_at_home_s=record.get("hold_at_home_s"),
                prompt_moves=bool(record.get("prompt_moves", False)))


class JacobianSource:
    """J-hat(n) by the configured estimator: "paper" (eq. 12, from the graph) or "small_moves" (central
    differences of the agent's own palm centres, probed at just the nodes it needs; probing is
    deterministic). `make_prober()` gives an object whose `jacobian(q, delta)` makes those moves."""

    def __init__(self, graph: PPSGraph, scale: float, settings: ReachSettings,
                 make_prober: Callable[[], object] | None = None):
        self.graph, self.scale, self.settings = graph, scale, settings
        self._make_prober, self._prober = make_prober, None
        self.lower, self.upper = np.array(graph.meta["joint_lower"]), np.array(graph.meta["joint_upper"])

    def __call__(self, n: int) -> np.ndarray | None:
        if self.settings.jacobian_estimator == "paper":
            return local_jacobian(self.graph, n, self.scale)
        jacobian = self.prober.jacobian(self.graph.q[n], self.settings.probe_delta)
        return jacobian if np.isfinite(jacobian).all() else None

    @property
    def prober(self):
        if self._prober is None:
            if self._make_prober is None:
                raise ValueError("the small-move estimator needs a prober (make_prober)")
            self._prober = self._make_prober()
        return self._prober

    def probe(self, q: np.ndarray) -> np.ndarray | None:
        """The small-move Jacobian at any configuration q, one-sided for a joint where one of its moves loses
        sight of the palm. A joint whose both moves lose it gets a zero row (the step leaves it be); None if
        fewer than three joints are left."""
        jacobian = self.prober.jacobian(np.asarray(q, float), self.settings.probe_delta, one_sided=True)
        known = np.isfinite(jacobian).all(axis=1)
        return np.where(known[:, None], jacobian, 0.0) if known.sum() >= 3 else None

    def observe(self, q: np.ndarray) -> np.ndarray:
        """The palm centre (scaled) the agent sees after moving to q."""
        return self.prober.observe(np.asarray(q, float))

    def moves_to(self, q: np.ndarray) -> bool:
        """Whether the robot goes to q when asked, or its collision avoidance refuses the move."""
        return bool(self.prober.moves_to(np.asarray(q, float)))

    def hand(self, q: np.ndarray):
        """The hand percept (`perception.HandPercept`) the agent sees after moving to q."""
        return self.prober.hand(np.asarray(q, float))

    def finger_line(self, q: np.ndarray) -> np.ndarray:
        """The finger line (scaled (u, v, d)) the agent sees after moving to q."""
        return self.prober.finger_line(np.asarray(q, float))

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Within the joint limits the agent saw while babbling."""
        return np.clip(q, self.lower, self.upper)


class ReachPolicy:
    """The reach policies of Exps 3, 5, 6 and 7, choosing n_f (and q_f*) from the target seen at home."""

    def __init__(self, jacobians: JacobianSource, name: str, prop: dict, feature: str):
        self.graph, self.name, self.prop, self.feature = jacobians.graph, name, prop, feature
        self.estimator = jacobians.settings.jacobian_estimator
        self.jacobians = jacobians
        self.centers = scaled_centers(self.graph.palm_center, jacobians.scale)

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


class Exp11Planner:
    """Exp 11's policy, as the paper gives it (section 5.3.2): among the candidate final nodes (eq. 11) the
    one minimising |C(g_f, o)|, q_f* by eq. 13, the pre-shape q_p* by eq. 15 reached through its nearest
    node n_n, then the straight final motion from q_p* to q_f*. (Exp 10's own conclusion is reported
    beside it: the paper's agent used what its Exp 10 found, which this method encodes.)"""

    def __init__(self, jacobians: JacobianSource, prop: dict, offset: dict):
        self.graph, self.prop, self.offset = jacobians.graph, prop, offset
        self.jacobians = jacobians
        self.centers = scaled_centers(self.graph.palm_center, jacobians.scale)

    def choose(self, objects) -> Plan:
        graph = self.graph
        if not objects:
            return Plan(path=[graph.home], n_f=graph.home, info={"policy": "no target seen: stay home"})
        target = objects[0]
        candidates = reach.candidate_final_nodes(graph, target.mask, target.depth_range, self.prop)
        n_f = grasp.aligned_candidate(graph, candidates, target.axis)
        if n_f is None:
            return Plan(path=[graph.home], n_f=graph.home,
                        info={"policy": "no usable candidate: stay home", "candidates": len(candidates)})
        path = graph.shortest_path(graph.home, n_f) if n_f != graph.home else [graph.home]
        g_f = graph.palm_center[n_f] - graph.hand_center[n_f]
        info = {"policy": "candidate with g_f across the target's axis", "candidates": len(candidates),
                "cos_g_f_o": grasp.cosine(g_f, target.axis)}
        jacobian = self.jacobians(n_f)
        if jacobian is None:
            return Plan(path=path, n_f=n_f, info={**info, "jacobian": "undetermined: n_f as stored"})
        goal = scaled_centers(target.center, self.jacobians.scale)
        q_final = self.jacobians.clip(jacobian_step(graph.q[n_f], self.centers[n_f], goal, jacobian))
        if self.offset["px"] <= 0:
            info["preshape"] = "none (no activation to learn the offset from)"
            return Plan(path=path, n_f=n_f, extra=[q_final], replace_last=len(path) > 1, q_f_star=q_final, info=info)
        q_pre = self.jacobians.clip(grasp.preshape_configuration(q_final, g_f, self.offset["px"], jacobian))
        n_n = grasp.nearest_node(graph, q_pre)
        path_n = graph.shortest_path(graph.home, n_n) if n_n != graph.home else [graph.home]
        info.update(preshape=f"eq. 15, {self.offset['px']:.1f} px", n_n=n_n, q_p_star=q_pre.tolist())
        return Plan(path=path_n, n_f=n_f, extra=[q_pre, q_final], q_f_star=q_final, info=info)
