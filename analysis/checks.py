"""Other learned things against ground truth: the graph's edges and the agent's palm percepts."""
import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.perception import iou
from pps_drake.analysis.jacobians import percentiles
from pps_drake.config import WorldConfig
from pps_drake.sim.labels import visual_label, visual_labels
from pps_drake.sim.models import HAND_BODIES
from pps_drake.sim.world import build_world


def edge_safety(graph: PPSGraph, truth) -> dict:
    """Each chain edge and each mu_e edge checked along its straight segment by Drake's collision checker."""
    safe = np.array([truth.segment_collision_free(graph.q[i], graph.q[j]) for i, j in graph.edges])
    chain, heuristic = safe[: graph.n_chain_edges], safe[graph.n_chain_edges:]
    unsafe = graph.edges[graph.n_chain_edges:][~heuristic]
    # What unsafe edges share: how close their lower endpoint brings the palm to the table top.
    height = np.array([truth.palm_point(q)[2] for q in graph.q]) - truth.config.scene.table_top_z
    low_end = np.minimum(height[graph.edges[:, 0]], height[graph.edges[:, 1]])[graph.n_chain_edges:]
    return {"chain_safe_fraction": float(chain.mean()), "heuristic_safe_fraction": float(heuristic.mean()),
            "heuristic_unsafe": int((~heuristic).sum()),
            "unsafe_edge_length_median": float(np.median(graph.lengths[graph.n_chain_edges:][~heuristic]))
            if len(unsafe) else None,
            "safe_edge_length_median": float(np.median(graph.lengths[graph.n_chain_edges:][heuristic]))
            if heuristic.any() else None,
            "unsafe_lower_palm_height_above_table_median_m": float(np.median(low_end[~heuristic])) if len(unsafe) else None,
            "safe_lower_palm_height_above_table_median_m": float(np.median(low_end[heuristic]))
            if heuristic.any() else None}, safe


def perception_check(graph: PPSGraph, world_config: WorldConfig, truth, nodes: np.ndarray) -> dict:
    """The stored palm masks and centres against the renderer's label image of the palm marker."""
    world = build_world(world_config.for_babbling())
    label = visual_label(world, world.plant.GetBodyByName("palm_marker", world.models.marker))
    hand_labels = [label] + [x for name in HAND_BODIES for x in visual_labels(world, world.plant.GetBodyByName(name))]
    context = world.create_context()
    scores, hand_scores, errors = [], [], []
    for i in nodes:
        world.place(context, graph.q[i], graph.aperture[i])
        labels = world.port("label_image").Eval(context).data[:, :, 0]
        marker = labels == label
        if marker.sum() >= 10:
            scores.append(iou(graph.palm_mask(i), marker))
            # The hand mask is the palm and the gripper near it: compare it with the true pixels of the
            # marker and the hand's bodies (wrist to fingertips).
            hand_scores.append(iou(graph.hand_mask(i), np.isin(labels, hand_labels)))
        if np.isfinite(graph.palm_center[i]).all():
            errors.append(np.hypot(*(graph.palm_center[i, :2] - truth.palm_uv_depth(graph.q[i])[:2])))
    return {"nodes_checked": int(len(nodes)), "palm_iou": percentiles(scores), "hand_iou": percentiles(hand_scores),
            "center_error_px": percentiles(errors)}
