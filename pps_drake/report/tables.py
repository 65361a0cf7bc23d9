"""`report.md`: every table of the paper beside ours, from a run's results.json (see pipeline.py)."""
from __future__ import annotations

from pps_drake.experiments.sets import REACH_SETS
from pps_drake.report import paper
from pps_drake.report.uncertainty import against, binomial_interval, count_of, rate_cell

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
    lines += held_in_and_predicted(results)
    if "exp1" in results:
        s, p = results["exp1"], paper.EXPERIMENT_1
        lines += ["## Experiment 1: the PPS graph", "", "| | ours | paper |", "| --- | --- | --- |"]
        for key in ("nodes", "chain_edges", "chain_edges_shorter_than_mean", "heuristic_edges_added", "total_edges"):
            lines.append(f"| {key.replace('_', ' ')} | {s.get(key, 'n/a'):,} | {p[key]:,} |")
        lines += [f"| mean chain edge length mu_e (rad) | {s['mean_chain_edge_length']:.3f} | (not reported) |", ""]
    if "exp2" in results:
        e2 = results["exp2"]
        chosen = results["exp4"]["chosen"]
        lines += ["## Experiment 2: exploring, the typical and the unusual outcome", ""]
        lines += exp2_table(e2["trajectories"], e2["iou_values"], e2["cluster_sizes"], e2["learned_boundary"])
        lines += ["## Experiment 4: P(bump | intersection), bumps/trials, ours (paper)", ""]
        lines += exp4_tables(results["exp4"]["tables"])
        lines += meet_rate_table(results["exp4"]["tables"], results["exp5"]["placements_with_candidates"],
                                 results["exp5"]["placements"])
        lines += [f"Chosen: {chosen['mask']}, {chosen['cell']} (paper: palm, mask_and_depth); distance "
                  f"{results['fig5']['chosen_feature']} (paper: f_c).", "",
                  "## Experiments 3, 5, 6, 7: reach reliability", ""]
        lines += reliability_table(results["reach_reliability"], results["reach_trials"])
    if "grasp" in results:
        lines += ["## Experiments 8, 11, 12: grasp outcomes, ours (paper)", ""] + grasp_outcome_table(results["grasp"])
        lines += ["## Experiment 9: aperture", ""] + exp9_table(results["exp9"])
        lines += ["## Experiment 10: the approach criterion", "", exp10_finding(results["exp10"]), "",
                  f"Exp 11's pre-shape offset: {results['exp11']['preshape_offset']['px']:.1f} px "
                  f"({results['exp11']['preshape_offset']['source']}; paper: {paper.PRESHAPE_OFFSET_PX:g} px). "
                  f"Exp 12: {results['exp12']['examples']} example grasps.", ""]
        differ = disagreements(results["grasp"])
        lines += [f"Agent and ground truth disagree on {len(differ)} trials"
                  + (": " + ", ".join(f"{d['trial']} (agent {d['agent']}, truth {d['truth']})" for d in differ)
                     if differ else "."), ""]
    if "exp13" in results:
        lines += exp13_section(results["exp13"])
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
        made_by = (t.get("code") or "")[:12]
        other = f"; made by pps_drake code {made_by}" if made_by and made_by != versions.get("pps_drake code") else ""
        lines.append(f"| {stage} | {t['wall_time_s']:.0f} s | {f'skipped (inputs unchanged{other})' if t['skipped'] else 'ran'} |")
    lines += ["", "Versions: " + ", ".join(f"{k} {v}" for k, v in versions.items()) + ".", "", "```yaml",
              results["config"].rstrip(), "```", ""]
    return "\n".join(lines)


def exp13_section(e: dict) -> list[str]:
    """Experiment 13 (beyond the paper): rates with 95 % Wilson intervals, agreement, attempts, ablation."""
    n = e["trials"]

    def rate(value: float) -> str:
        return rate_cell(value, n)
    lines = ["## Experiment 13, beyond the paper: the approach along the gripper axis", "",
             "Not in the paper: the agent sees the block as its whole silhouette in depth (its shaded faces "
             "too), starts from a configuration whose gripper vector is perpendicular to the block's axis and "
             "points at one of its faces (the edges of its top face, seen in depth), servos its palm (eq. 13, "
             "repeated on its own percepts) to a pre-grasp point on its gripper axis (the normal of the plane "
             "its finger line sweeps as its wrist rolls), "
             "moves along that axis into the block (Exp 10's criteria), rolls its wrist so that the finger line "
             "it sees is perpendicular to the block's axis (section 5.4.1), keeps its path off the nodes and "
             "swept edges Exp 4 says meet the block, carries a grasped block home lifted toward the camera over "
             "high nodes, grows nodes where it reached safely, and tries again after a detected miss or bump. "
             f"{n} placements (those of Exps 3-12), 95 % Wilson intervals.", "",
             "Reach counts a placement's attempts (any one); the outcomes are each placement's last attempt's.", "",
             "| | agent [95 % CI] | ground truth |", "| --- | --- | --- |",
             f"| reach l (sensed at the end of the approach) | {rate(e['reach']['l'])} | |",
             f"| reach m (sensed at all) | {rate(e['reach']['m'])} | |",
             f"| reach r (a real contact that moved the block) | | {rate(e['reach']['r'])} |"]
    lines += [f"| {outcome.replace('_', ' ')} | {rate(e['outcomes'][outcome])} | {_pct(e['truth_outcomes'][outcome])} |"
              for outcome in e["outcomes"]]
    lines += ["", f"Attempts per placement: {e['attempts_per_trial']:.2f}. The agent's five-way outcome agrees with "
              f"Drake's on {_pct(e['agreement_with_truth'])} of attempts, its grasp-or-not verdict on "
              f"{_pct(e['grasp_agreement'])} of placements. Grown nodes: {e['grown_nodes']}.", ""]
    ablation = e["ablation"]
    if ablation["placements"]:
        k = ablation["placements"]
        lines += [f"Ablation, on the first {k} placement{'s' if k != 1 else ''}: each ingredient off in turn.", "",
                  "| | reach l | grasps (agent) | grasps (truth) | attempts |", "| --- | --- | --- | --- | --- |"]
        for name, row in ablation.items():
            if name != "placements":
                label = "all on" if name == "all_on" else f"without {name}"
                lines.append(f"| {label} | {_pct(row['reach_l'])} | {_pct(row['grasps'])} | "
                             f"{_pct(row['ground_truth_grasp_rate'])} | {row['attempts_per_trial']:.2f} |")
        lines.append("")
    return lines


def held_in_and_predicted(results: dict) -> list[str]:
    """The split of the paper's figures: those a set-up may be identified from (`pps-drake identify`), and
    the predictions, never fitted; each of ours beside the paper's."""
    held, predicted = [], []
    if "exp1" in results:
        e1 = results["exp1"]
        held += [f"| Exp 1 chain edges shorter than μ_e | {e1['chain_edges_shorter_than_mean']:,} | "
                 f"{paper.EXPERIMENT_1['chain_edges_shorter_than_mean']:,} |",
                 f"| Exp 1 μ_e edges | {e1['heuristic_edges_added']:,} | {paper.EXPERIMENT_1['heuristic_edges_added']:,} |"]
    if "exp2" in results:
        e2, bumps = results["exp2"], results["exp2"]["cluster_sizes"]["bump"]
        per_21 = f"{21 * e2['trajectories'] / bumps:.0f}" if bumps else "n/a (no bump)"
        held.append(f"| Exp 2 trajectories per 21 bumps | {per_21} ({e2['trajectories']} for {bumps}) | "
                    f"{paper.EXPERIMENT_2['trajectories']} |")
        rates, n = results["exp4"]["meet_rates"], results["exp4"]["observations"]
        theirs = paper_meet_rates()
        for kind in ("palm", "hand", "edge"):
            for test in ("mask", "depth"):
                held.append(f"| Exp 4 {kind} {test} meets | {rate_cell(rates[kind][test], n)} | "
                            f"{theirs['meet_rates'][kind][test]:.1%} |")
        e5 = results["exp5"]
        held.append(f"| Exp 5 placements with a candidate | {e5['placements_with_candidates']} of {e5['placements']} | "
                    f"{paper.EXPERIMENT_5_PLACEMENTS_WITH_CANDIDATES} of 40 |")
        for name in REACH_SETS:
            l_rate, trials = results["reach_reliability"][name]["l"], results["reach_trials"][name]
            interval = binomial_interval(count_of(l_rate, trials), trials)
            predicted.append(f"| Exp {name[3:]} reach l | {rate_cell(l_rate, trials)} | "
                             f"{_pct(paper.REACH_RELIABILITY[name])} | {against(paper.REACH_RELIABILITY[name], interval)} |")
    if "grasp" in results:
        for name, g in results["grasp"].items():
            theirs, n = paper.GRASP_OUTCOMES[name][0], g["trials"]
            interval = binomial_interval(count_of(g["outcomes"]["grasp"], n), n)
            predicted.append(f"| {paper.GRASP_SET_TITLES[name]} grasps | {rate_cell(g['outcomes']['grasp'], n)} | "
                             f"{_pct(theirs)} | {against(theirs, interval)} |")
    if not held:
        return []
    lines = ["## Held in and predicted", "",
             "Held in: the figures from which the paper's unreported set-up (camera, table, blocks, depth range) may "
             "be identified (`pps-drake identify`, docs/experiments.md). Predicted: every other figure, never "
             "fitted to the paper's.", "", "| held in | ours | paper |", "| --- | --- | --- |", *held, ""]
    if predicted:
        lines += ["| predicted | ours [95 % CI] | paper | paper against ours |", "| --- | --- | --- | --- |",
                  *predicted, ""]
    return lines


# ---- the paper's tables, ours beside its (shared by report.md, reach.md and grasp.md) --------------------
def exp2_table(trajectories: int, iou_values: int, cluster_sizes: dict, boundary: float) -> list[str]:
    p = paper.EXPERIMENT_2
    return ["| Experiment 2 | ours | paper |", "| --- | --- | --- |",
            f"| trajectories | {trajectories} | {p['trajectories']} |",
            f"| IOU values | {iou_values} | {p['iou_values']} |",
            f"| no change (typical cluster) | {cluster_sizes['no_change']} | {p['no_change']} |",
            f"| bump (unusual cluster) | {cluster_sizes['bump']} | {p['bump']} |",
            f"| learned IOU boundary | {boundary:.3f} | (not reported) |", ""]


def exp4_tables(tables: dict) -> list[str]:
    """The three 2x2 tables of P(bump | intersection), bumps/trials, ours (paper)."""
    lines = []
    for kind in ("palm", "hand", "edge"):
        t, p = tables[kind], paper.EXPERIMENT_4[kind]
        cell = lambda c, t=t, p=p: f"{t[c][0]}/{t[c][1]} ({p[c][0]}/{p[c][1]})"
        lines += [f"| {kind} | depth meets | depth apart |", "| --- | --- | --- |",
                  f"| mask meets | {cell('mask_and_depth')} | {cell('mask_only')} |",
                  f"| mask apart | {cell('depth_only')} | {cell('neither')} |", ""]
    return lines


def exp4_meet_rates(tables: dict) -> dict:
    """Exp 4's observations (one per Exp 2 trajectory and block) and, for the palm, the hand and the swept
    edge, the fraction where the final node's stored mask meets the block's, and where its depth range does
    (from the 2x2 tables of [bumps, observations]; the paper's palm mask: 39 of 306)."""
    rates, observations = {}, 0
    for kind, t in tables.items():
        observations = sum(t[cell][1] for cell in ("mask_and_depth", "mask_only", "depth_only", "neither"))
        n = max(observations, 1)
        rates[kind] = {"mask": (t["mask_and_depth"][1] + t["mask_only"][1]) / n,
                       "depth": (t["mask_and_depth"][1] + t["depth_only"][1]) / n}
    return {"meet_rates": rates, "observations": observations}


def paper_meet_rates() -> dict:
    """The paper's Exp 4 meet rates, from its own tables."""
    return exp4_meet_rates({k: v for k, v in paper.EXPERIMENT_4.items() if k != "chosen"})


def placements_with_candidates(trials: list[dict]) -> int:
    """Exp 5's placements whose target had at least one candidate final node (eq. 11)."""
    return sum(1 for t in trials if t.get("info", {}).get("candidates", 0) > 0)


def meet_rate_table(tables: dict, with_candidates: int | None = None, placements: int | None = None) -> list[str]:
    """Exp 4's meet rates (the stored mask, or depth range, of the final node meeting the block's) from its
    2x2 tables, with their 95 % intervals, beside the paper's; and Exp 5's placements with a candidate."""
    exp4, theirs = exp4_meet_rates(tables), paper_meet_rates()
    n, n_paper = exp4["observations"], theirs["observations"]
    lines = [f"Meet rates over Exp 2's observations (ours of {n}, the paper's of {n_paper}):", "",
             "| property | ours [95 % CI] | paper | paper against ours |", "| --- | --- | --- | --- |"]
    for kind in ("palm", "hand", "edge"):
        for test in ("mask", "depth"):
            ours, p = exp4["meet_rates"][kind][test], theirs["meet_rates"][kind][test]
            interval = binomial_interval(count_of(ours, n), n)
            lines.append(f"| {kind} {test} meets | {rate_cell(ours, n)} | {p:.1%} "
                         f"({count_of(p, n_paper)}/{n_paper}) | {against(p, interval)} |")
    if with_candidates is not None:
        lines += ["", f"Exp 5: {with_candidates} of {placements} placements have a candidate final node "
                      f"(paper: {paper.EXPERIMENT_5_PLACEMENTS_WITH_CANDIDATES} of 40)."]
    return lines + [""]


def reliability_table(reliability: dict, trials: dict) -> list[str]:
    """Fig. 7's criteria per reach policy with their 95 % intervals, and the paper's l against ours."""
    lines = ["| reach policy | l (bump seen at n_f) | m (seen anywhere) | r (real, ground truth) | paper (l) "
             "| paper against l |", "| --- | --- | --- | --- | --- | --- |"]
    for name in REACH_SETS:
        r, n = reliability[name], trials[name]
        interval = binomial_interval(count_of(r["l"], n), n)
        lines.append(f"| Exp {name[3:]}: {paper.REACH_POLICIES[name]} | {rate_cell(r['l'], n)} | "
                     f"{rate_cell(r['m'], n)} | {rate_cell(r['r'], n)} | {_pct(paper.REACH_RELIABILITY[name])} | "
                     f"{against(paper.REACH_RELIABILITY[name], interval)} |")
    return lines + ["", "Brackets: 95 % binomial intervals (Wilson). \"paper against l\" says where the paper's "
                        "figure lies: inside our interval, above it or below it.", ""]


def grasp_outcome_table(sets: dict) -> list[str]:
    """The grasp outcome table of Exps 8, 11, 12 (the agent's outcomes, with 95 % intervals, the paper's in
    parentheses and where it lies against ours), with the ground truth's grasps."""
    from pps_drake.agent.grasp import OUTCOMES
    lines = ["| trial set | grasp | weak grasp | Palmar bump | bump | miss | ground-truth grasp "
             "| agent = truth (all / grasp or not) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, g in sets.items():
        n = g["trials"]
        cells = []
        for outcome, theirs in zip(OUTCOMES, paper.GRASP_OUTCOMES[name]):
            ours = g["outcomes"][outcome]
            where = against(theirs, binomial_interval(count_of(ours, n), n))
            cells.append(f"{rate_cell(ours, n)} ({theirs:.1%}, {where})")
        lines.append(f"| {paper.GRASP_SET_TITLES[name]} | " + " | ".join(cells)
                     + f" | {rate_cell(g['ground_truth_grasp_rate'], n)} | {g['agreement']:.0%} / "
                       f"{g['grasp_agreement']:.0%} |")
    return lines + ["", "Each cell: ours [95 % binomial interval] (the paper's, and whether it lies inside our "
                        "interval, above it or below it).", ""]


def exp9_table(exp9: dict) -> list[str]:
    lines = ["| aperture | reach observed | reach real (ground truth) | reflex activations | grasps |",
             "| --- | --- | --- | --- | --- |"]
    for a, r in exp9["apertures"].items():
        n = r["trials"]
        lines.append(f"| {a} % | {rate_cell(r['reach_rate'], n)} | {rate_cell(r['ground_truth_reach_rate'], n)} | "
                     f"{rate_cell(r['activation_rate'], n)} | {rate_cell(r['outcomes']['grasp'], n)} |")
    return lines + ["", f"Chosen aperture {exp9['chosen_aperture']:g} % (paper: 100 %; {paper.EXPERIMENT_9}).", ""]


def exp10_finding(exp10: dict) -> str:
    c = exp10["criterion"]
    return (f"From {exp10['trajectories']} trajectories ({exp10['activations']} activations): activations are "
            f"likeliest at C = {c['motion_cosine']:g} among the hand and motion vectors and at |C| = "
            f"{c['axis_abs_cosine']:g} with the target's axis (paper: {paper.EXPERIMENT_10}). Exp 11 plans as the "
            "paper's agent did: n_f minimising |C(g_f, o)|, the pre-shape of eq. 15.")


def disagreements(sets: dict) -> list[dict]:
    """The trials where the agent's outcome and the ground truth's differ, each once."""
    return list({d["trial"]: d for g in sets.values() for d in g["disagreements"]}.values())
