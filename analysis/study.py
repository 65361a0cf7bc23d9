"""`pps-drake analyze`: the ground-truth study of a saved graph, written to a folder."""
import io
from pathlib import Path

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.analysis.checks import edge_safety, perception_check
from pps_drake.analysis.jacobians import jacobian_study
from pps_drake.config import RunConfig, dump_config
from pps_drake.experiments.graph_world import graph_config
from pps_drake.experiments.trial_world import agent_depth_scale
from pps_drake.fileio import write_atomic, write_json
from pps_drake.runlock import RunLock
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.probe import SmallMoveProber


def run_config_of(graph: PPSGraph) -> RunConfig:
    """The RunConfig the graph was babbled with (from its metadata), or the defaults."""
    return graph_config(graph) or RunConfig()


def analyze(graph_path, out_dir, perception_nodes: int = 200, probe_nodes: int = 150) -> dict:
    """The study of the graph at `graph_path`, written to `out_dir` (held by this run while it writes)."""
    with RunLock(out_dir):
        return _analyze(graph_path, out_dir, perception_nodes, probe_nodes)


def _analyze(graph_path, out_dir, perception_nodes: int, probe_nodes: int) -> dict:
    graph = PPSGraph.load(graph_path)
    config = run_config_of(graph)
    truth = GroundTruth(config.world)
    scale = agent_depth_scale(config, graph)  # the agent's own units, as its estimators used them
    prober = SmallMoveProber(config, graph.self_model, scale) if probe_nodes else None
    jacobian, arrays = jacobian_study(graph, truth, scale, seed=config.seed, probe=prober, probe_nodes=probe_nodes)
    edges, safe = edge_safety(graph, truth)
    nodes = np.random.default_rng(config.seed).choice(graph.n_nodes, min(perception_nodes, graph.n_nodes),
                                                      replace=False)
    perception = perception_check(graph, config.world, truth, np.sort(nodes))
    results = {"graph": str(graph_path), "jacobian": jacobian, "edges": edges, "perception": perception}
    out = Path(out_dir)
    write_json(out / "analysis.json", results)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, edge_safe=safe, q=graph.q, **arrays)
    write_atomic(out / "analysis_nodes.npz", buffer.getvalue())
    write_atomic(out / "analysis.md", markdown(results))
    write_atomic(out / "config.yaml", dump_config(config))
    figures(arrays, jacobian, out)
    return results


def figures(arrays: dict, jacobian: dict, out: Path) -> None:
    """Error histograms of the estimators, the error against graph size, and against neighbour distance."""
    from matplotlib.figure import Figure

    from pps_drake.report.figures import save
    fig = Figure(figsize=(14, 4), dpi=110)
    axes = fig.subplots(1, 3)
    bins = np.linspace(0, 1.5, 31)
    for name, key in (("paper's estimator", "paper_rel_frobenius_error"), ("oracle (true centres)", "oracle_rel_frobenius_error")):
        v = arrays[key]
        axes[0].hist(v[np.isfinite(v)], bins=bins, alpha=0.5, label=name)
    if "small_moves_jacobian" in arrays:
        nodes = arrays["small_moves_nodes"]
        v = np.linalg.norm(arrays["small_moves_jacobian"] - arrays["true_jacobian"][nodes], axis=(1, 2)) / \
            np.linalg.norm(arrays["true_jacobian"][nodes], axis=(1, 2))
        axes[0].hist(v[np.isfinite(v)], bins=bins, alpha=0.7, label="small moves off the graph")
    axes[0].set_xlabel("relative Frobenius error of J-hat")
    axes[0].set_ylabel("nodes")
    axes[0].legend()
    sizes = jacobian["paper_by_graph_size"]
    axes[1].plot([int(n) for n in sizes], [sizes[n]["p50"] for n in sizes], "o-", label="median")
    axes[1].plot([int(n) for n in sizes], [sizes[n]["p90"] for n in sizes], "s--", label="90th percentile")
    axes[1].set_xlabel("graph size N (prefixes of the same babbling run)")
    axes[1].set_ylabel("paper's estimator: relative error")
    axes[1].legend()
    d, e = arrays["neighbour_distance"], arrays["paper_rel_frobenius_error"]
    ok = np.isfinite(d) & np.isfinite(e)
    axes[2].scatter(d[ok], e[ok], s=2, alpha=0.4)
    axes[2].set_xlabel("median distance to the node's neighbours (rad)")
    axes[2].set_ylabel("paper's estimator: relative error")
    axes[2].set_ylim(0, 2)
    fig.suptitle("Learned local Jacobians against Drake's true image Jacobian (ground truth)")
    save(fig, out / "jacobian_errors.png")


def markdown(results: dict) -> str:
    j, e, p = results["jacobian"], results["edges"], results["perception"]
    lines = ["# What the agent learned, against Drake's ground truth", "",
             f"Graph: {results['graph']} ({j['nodes']} nodes; {j['nodes_without_a_determined_fit']} without a "
             f"determined fit; depth scale {j['depth_scale_px_per_m']:.1f} px/m).", "",
             "| local Jacobian (eq. 12) | rel. Frobenius error p10 / p50 / p90 | eq. 13 step error (10 px) p50 |",
             "| --- | --- | --- |"]
    for name, label in (("paper", "paper's estimator (graph neighbours, own percepts)"),
                        ("oracle", "same neighbours, true palm centres")):
        r = j[name]["rel_frobenius_error"]
        lines.append(f"| {label} | {r['p10']:.2f} / {r['p50']:.2f} / {r['p90']:.2f} | "
                     f"{j[name]['step_error_10px']['p50']:.2f} |")
    if "small_moves" in j:
        m, r = j["small_moves"], j["small_moves"]["rel_frobenius_error"]
        q = m["paper_on_same_nodes_rel_frobenius_error"]
        lines.append(f"| small moves off the graph (delta {m['delta_rad']} rad, {m['frames_per_node']:.0f} frames a "
                     f"node; {m['nodes']} nodes, determined at {m['determined_fraction']:.0%}) | "
                     f"{r['p10']:.2f} / {r['p50']:.2f} / {r['p90']:.2f} | {m['step_error_10px']['p50']:.2f} |")
        lines.append(f"| paper's estimator on those nodes | {q['p10']:.2f} / {q['p50']:.2f} / {q['p90']:.2f} | "
                     f"{m['paper_on_same_nodes_step_error_10px']['p50']:.2f} |")
    if "end_to_end_step_px" in j:
        e2e = j["end_to_end_step_px"]
        lines += ["", f"One eq. 13 step towards seeded targets, rendered: palm-target distance median "
                      f"{e2e['before']['p50']:.2f} px before; {e2e['paper']['p50']:.2f} px after the paper's step, "
                      f"{e2e['small_moves']['p50']:.2f} px after the small-move step."]
    lines += ["", f"Edges safe by Drake's collision checker: chain {e['chain_safe_fraction']:.1%}, mu_e rule "
              f"{e['heuristic_safe_fraction']:.1%} ({e['heuristic_unsafe']} unsafe).", "",
              f"Palm percepts at {p['nodes_checked']} nodes: mask IoU against the marker's label median "
              f"{p['palm_iou'].get('p50', float('nan')):.2f}; hand mask IoU against the hand's labels median "
              f"{p['hand_iou'].get('p50', float('nan')):.2f}; centre error median "
              f"{p['center_error_px'].get('p50', float('nan')):.2f} px."]
    return "\n".join(lines) + "\n"
