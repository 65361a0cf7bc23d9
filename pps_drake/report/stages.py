"""Each trial stage's own outputs: reach.md and grasp.md beside the paper's tables, exp13.md, their JSON and
figures."""
from __future__ import annotations

import json
from pathlib import Path

from pps_drake.config import RunConfig, dump_config
from pps_drake.experiments.sets import GRASP_SETS, REACH_SETS
from pps_drake.fileio import write_atomic, write_json
from pps_drake.report.figures import figure_5, figure_7, figure_9, figure_11, figure_12
from pps_drake.report.paper import REACH_RELIABILITY
from pps_drake.report.tables import (
    disagreements,
    exp2_table,
    exp4_tables,
    exp9_table,
    exp10_finding,
    exp13_section,
    grasp_outcome_table,
    meet_rate_table,
    placements_with_candidates,
    reliability_table,
)


def reach_markdown(results: dict) -> str:
    """The reach results beside the paper's (values typed in from the paper, see pps_drake/report/paper.py)."""
    e2, chosen = results["exp2"], results["exp4"]["chosen"]
    lines = ["# Reach: Experiments 2-7, ours beside the paper's (Juett and Kuipers 2019, section 4)", ""]
    lines += exp2_table(e2["trajectories"], len(e2["iou_values"]), e2["cluster_sizes"], e2["learned_boundary"])
    lines += ["Experiment 4: P(bump | intersections) as bumps/trials, ours (paper).", ""]
    lines += exp4_tables(results["exp4"]["tables"])
    lines += meet_rate_table(results["exp4"]["tables"], placements_with_candidates(results["exp5"]["trials"]),
                             len(results["exp5"]["trials"]))
    lines += [f"Chosen property: {chosen['mask']}, {chosen['cell']} (paper: palm, mask_and_depth). "
              f"Chosen distance (Fig. 5): {results['fig5']['chosen_feature']} (paper: f_c). "
              f"Depth scale: {results['depth_scale_px_per_m']:.1f} px per metre.", ""]
    lines += reliability_table({name: results[name]["reliability"] for name in REACH_SETS},
                               {name: len(results[name]["trials"]) for name in REACH_SETS})
    return "\n".join(lines)


def write_reach_outputs(results: dict, out_dir: str | Path, config: RunConfig) -> None:
    out = Path(out_dir)
    slim = json.loads(json.dumps(results, default=lambda v: v.tolist() if hasattr(v, "tolist") else v.item()))
    for key in ("exp2", *REACH_SETS):
        for record in slim[key].get("records", slim[key].get("trials", [])):
            record.pop("object_masks", None)
    write_json(out / "reach.json", slim)
    write_atomic(out / "reach.md", reach_markdown(results))
    write_atomic(out / "config.yaml", dump_config(config))
    figure_5(results["fig5"], out / "fig5.png")
    figure_7(results, REACH_RELIABILITY, out / "fig7.png")


def grasp_markdown(results: dict) -> str:
    """The grasp results beside the paper's (values typed in from the paper, see pps_drake/report/paper.py)."""
    c = results["exp10"]["criterion"]
    lines = ["# Grasp: Experiments 8-12, ours beside the paper's (Juett and Kuipers 2019, section 5)", "",
             "Outcome fractions as the agent classified them, ours (paper). Ground truth: the block held by both "
             "finger pads at every node of the way home.", ""]
    lines += grasp_outcome_table({name: results[name] for name in GRASP_SETS})
    lines += ["Experiment 9: Exp 7's trajectories at each aperture.", ""] + exp9_table(results["exp9"])
    lines += [f"Experiment 10. {exp10_finding(results['exp10'])}", "",
              "| pooled | -1 | -0.5 | 0 | 0.5 | 1 |", "| --- | --- | --- | --- | --- | --- |",
              "| hand and motion pairs | " + " | ".join(f"{a}/{n}" for a, n in c["pooled_motion"].values()) + " |",
              "| pairs with the axis, by abs(C) | | | " + " | ".join(f"{a}/{n}" for a, n in c["pooled_axis"].values())
              + " |", ""]
    off = results["exp11"]["preshape_offset"]
    lines += [f"Experiment 11: pre-shape offset {off['px']:.1f} px ({off['source']}, {off['activations']} "
              "activations; paper: 21 px on its robot).", "",
              f"Experiment 12: {len(results['exp12']['examples'])} example grasps; rounds: "
              + ", ".join(f"{r['retried']} retried, {r['grasps']} grasps" for r in results["exp12"]["rounds"]) + ".", ""]
    differ = disagreements({name: results[name] for name in GRASP_SETS})
    if differ:
        lines += ["Where the agent's classification and the ground truth differ:", ""]
        lines += [f"- {d['trial']}: agent {d['agent']}, truth {d['truth']}" for d in differ]
    else:
        lines.append("The agent's classification agrees with the ground truth on every trial.")
    return "\n".join(lines) + "\n"


def write_grasp_outputs(results: dict, out_dir: str | Path, config: RunConfig) -> None:
    out = Path(out_dir)
    write_json(out / "grasp.json", results)
    write_atomic(out / "grasp.md", grasp_markdown(results))
    write_atomic(out / "config.yaml", dump_config(config))
    figure_9(results["exp9"], out / "fig9.png")
    figure_11(results, out / "fig11.png")
    figure_12(results, config, out / "fig12.png")


def exp13_markdown(results: dict) -> str:
    """Exp 13's own page: its rates, the ablation, every attempt's outcome beside Drake's, and wall times."""
    e = results["exp13"]
    lines = ["# Experiment 13, beyond the paper", ""] + exp13_section(e)[2:]
    wall = e["wall_time_per_attempt_s"]
    if wall["median"] is not None:
        lines += [f"Wall time per attempt: median {wall['median']:.2f} s, mean {wall['mean']:.2f} s.", ""]
    lines += ["| placement | attempts: agent (truth) |", "| --- | --- |"]
    lines += [f"| {p['placement_index']} | " + ", ".join(f"{a['grasp']['agent']} ({a['grasp']['truth']})"
                                                        for a in p["attempts"]) + " |" for p in e["placements"]]
    return "\n".join(lines) + "\n"


def write_exp13_outputs(results: dict, out_dir: str | Path, config: RunConfig) -> None:
    out = Path(out_dir)
    write_json(out / "exp13.json", results)
    write_atomic(out / "exp13.md", exp13_markdown(results))
    write_atomic(out / "config.yaml", dump_config(config))
