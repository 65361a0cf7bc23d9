"""`report.md`: every table of the paper beside ours, from a run's results.json (see pipeline.py)."""
from __future__ import annotations

from pps_drake import paper

FIGURES = [("graph.fig3a.png", "Fig. 3(a): palm centres of the nodes (agent's percepts)"),
           ("graph.fig3b.png", "Fig. 3(b): true palm points (ground truth)"),
           ("reach/fig5.png", "Fig. 5: distance features against bumps"),
           ("reach/fig7.png", "Fig. 7: reach reliability"),
           ("grasp/fig9.png", "Fig. 9: aperture against reach and reflex"),
           ("grasp/fig11.png", "Fig. 11: grasp outcomes"),
           ("grasp/fig12.png", "Fig. 12: placements by outcome"),
           ("analysis/jacobian_errors.png", "Learned against true Jacobians (ground truth)")]


def _pct(x) -> str:
    return "n/a" if x is None else f"{x:.1%}"


def report_markdown(results: dict, timings: dict, versions: dict) -> str:
    lines = ["# pps_drake: the paper reproduced (Juett and Kuipers 2019), ours beside the paper's", "",
             f"Seed {results['seed']}. Paper: one run on a physical Baxter, 40 placements per evaluation. Every "
             "figure here was measured in this run; the config is at the end.", ""]
    if "exp1" in results:
        s, p = results["exp1"], paper.EXPERIMENT_1
        lines += ["## Experiment 1: the PPS graph", "", "| | ours | paper |", "| --- | --- | --- |"]
        for key in ("nodes", "chain_edges", "chain_edges_shorter_than_mean", "heuristic_edges_added", "total_edges"):
            lines.append(f"| {key.replace('_', ' ')} | {s.get(key, 'n/a'):,} | {p[key]:,} |")
        lines += [f"| mean chain edge length mu_e (rad) | {s['mean_chain_edge_length']:.3f} | (not reported) |", ""]
    if "exp2" in results:
        e2, p2 = results["exp2"], paper.EXPERIMENT_2
        lines += ["## Experiment 2: exploring, the typical and the unusual outcome", "",
                  "| | ours | paper |", "| --- | --- | --- |",
                  f"| trajectories | {e2['trajectories']} | {p2['trajectories']} |",
                  f"| IOU values | {e2['iou_values']} | {p2['iou_values']} |",
                  f"| no change | {e2['cluster_sizes']['no_change']} | {p2['no_change']} |",
                  f"| bump | {e2['cluster_sizes']['bump']} | {p2['bump']} |",
                  f"| learned IOU boundary | {e2['learned_boundary']:.3f} | (not reported) |", "",
                  "## Experiment 4: P(bump | intersection), bumps/trials, ours (paper)", ""]
        for kind in ("palm", "hand", "edge"):
            t, p4 = results["exp4"]["tables"][kind], paper.EXPERIMENT_4[kind]
            cell = lambda c: f"{t[c][0]}/{t[c][1]} ({p4[c][0]}/{p4[c][1]})"  # noqa: E731
            lines += [f"| {kind} | depth meets | depth apart |", "| --- | --- | --- |",
                      f"| mask meets | {cell('mask_and_depth')} | {cell('mask_only')} |",
                      f"| mask apart | {cell('depth_only')} | {cell('neither')} |", ""]
        chosen = results["exp4"]["chosen"]
        lines += [f"Chosen: {chosen['mask']}, {chosen['cell']} (paper: palm, mask_and_depth); distance "
                  f"{results['fig5']['chosen_feature']} (paper: f_c).", "",
                  "## Experiments 3, 5, 6, 7: reach reliability", "",
                  "| policy | l (seen at n_f) | m (seen anywhere) | r (real, ground truth) | paper (l) |",
                  "| --- | --- | --- | --- | --- |"]
        for name in ("exp3", "exp5", "exp6", "exp7"):
            r = results["reach_reliability"][name]
            lines.append(f"| Exp {name[3:]}: {paper.REACH_POLICIES[name]} | {_pct(r['l'])} | {_pct(r['m'])} | "
                         f"{_pct(r['r'])} | {_pct(paper.REACH_RELIABILITY[name])} |")
        lines.append("")
    if "grasp" in results:
        from pps_drake.grasp import OUTCOMES
        lines += ["## Experiments 8, 11, 12: grasp outcomes, ours (paper)", "",
                  "| trial set | grasp | weak grasp | Palmar bump | bump | miss | ground-truth grasp "
                  "| agent = truth (all / grasp or not) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for name, g in results["grasp"].items():
            cells = [f"{g['outcomes'][k]:.1%} ({v:.1%})" for k, v in zip(OUTCOMES, paper.GRASP_OUTCOMES[name])]
            lines.append(f"| {paper.GRASP_SETS[name]} | " + " | ".join(cells)
                         + f" | {_pct(g['ground_truth_grasp_rate'])} | {g['agreement']:.0%} / {g['grasp_agreement']:.0%} |")
        lines += ["", "## Experiment 9: aperture", "",
                  "| aperture | reach observed | reach real | reflex activations | grasps |", "| --- | --- | --- | --- | --- |"]
        for a, r in results["exp9"]["apertures"].items():
            lines.append(f"| {a} % | {_pct(r['reach_rate'])} | {_pct(r['ground_truth_reach_rate'])} | "
                         f"{_pct(r['activation_rate'])} | {_pct(r['outcomes']['grasp'])} |")
        c = results["exp10"]["criterion"]
        lines += ["", f"Chosen aperture {results['exp9']['chosen_aperture']:g} % (paper: 100 %; {paper.EXPERIMENT_9}).", "",
                  "## Experiment 10: the approach criterion", "",
                  f"From {results['exp10']['trajectories']} trajectories ({results['exp10']['activations']} activations): "
                  f"activations likeliest at C = "
                  f"{c['motion_cosine']:g} among the hand and motion vectors, |C| = {c['axis_abs_cosine']:g} with "
                  f"the target's axis (paper: {paper.EXPERIMENT_10}).", "",
                  f"Exp 11's pre-shape offset: {results['exp11']['preshape_offset']['px']:.1f} px "
                  f"({results['exp11']['preshape_offset']['source']}; paper: {paper.PRESHAPE_OFFSET_PX:g} px). "
                  f"Exp 12: {results['exp12']['examples']} example grasps.", ""]
        disagreements = list({d["trial"]: d for g in results["grasp"].values() for d in g["disagreements"]}.values())
        lines += [f"Agent and ground truth disagree on {len(disagreements)} trials"
                  + (": " + ", ".join(f"{d['trial']} (agent {d['agent']}, truth {d['truth']})" for d in disagreements)
                     if disagreements else "."), ""]
    if "analysis" in results:
        a = results["analysis"]
        small = a["small_moves_rel_error_p50"]
        lines += ["## Ground truth: what the agent learned, checked by Drake", "",
                  f"- local Jacobian (eq. 12) relative error, median: {a['paper_rel_error_p50']:.2f} (the same fit with "
                  f"true palm centres: {a['oracle_rel_error_p50']:.2f}"
                  + (f"; small moves off the graph: {small:.2f})" if small is not None else ")"),
                  f"- edges safe by the collision checker: chain {_pct(a['chain_edges_safe'])}, mu_e rule "
                  f"{_pct(a['heuristic_edges_safe'])}",
                  f"- palm mask IoU against the renderer's labels, median: {a['palm_iou_p50']:.2f}", ""]
    lines += ["## Figures", ""] + [f"- [{label}]({path})" for path, label in FIGURES] + [""]
    lines += ["## Stages, versions and config", "", "| stage | wall time | |", "| --- | --- | --- |"]
    for stage, t in timings.items():
        lines.append(f"| {stage} | {t['wall_time_s']:.0f} s | {'skipped (inputs unchanged)' if t['skipped'] else 'ran'} |")
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + ".", "", "```yaml",
              results["config"].rstrip(), "```", ""]
    return "\n".join(lines)
