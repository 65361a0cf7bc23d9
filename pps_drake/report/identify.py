"""`pps-drake identify`'s outputs: identify.json, identify.md (every set-up's held-in statistics beside the
paper's, and its distance to them) and identify.png (how each set-up moves each statistic)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pps_drake.experiments.identify import log_ratio
from pps_drake.fileio import write_atomic, write_json
from pps_drake.report.figures import save

LABELS = {"exp1.chain_edges_shorter_than_mean": "Exp 1 chain < μ_e", "exp1.mu_e_edges": "Exp 1 μ_e edges",
          "exp2.trajectories_per_21_bumps": "Exp 2 traj. / 21 bumps",
          "exp4.palm.mask": "palm mask", "exp4.palm.depth": "palm depth", "exp4.hand.mask": "hand mask",
          "exp4.hand.depth": "hand depth", "exp4.edge.mask": "edge mask", "exp4.edge.depth": "edge depth",
          "exp5.placements_with_candidates": "Exp 5 with candidates"}


def cell(value) -> str:
    count, total = value
    if total is None:
        return f"{count:,.0f}" if np.isfinite(count) else "∞"
    return f"{count}/{total} ({100 * count / max(total, 1):.1f} %)"


def markdown(study: dict) -> str:
    paper = study["paper"]
    keys = list(paper)
    lines = ["# The paper's set-up, identified from its held-in figures", "",
             "Held in (the only figures compared here): Exp 1's chain edges shorter than μ_e and μ_e edges, Exp 2's "
             "trajectories per 21 bumps, Exp 4's mask- and depth-meet rates of palm, hand and swept edge (over Exp 2's "
             "observations), Exp 5's placements with a non-empty candidate set. Exps 3 and 5-7's reliabilities and "
             "Exps 8-12 are predictions, never compared here.", "",
             "Estimated without dynamics (pps_drake/experiments/identify.py): a bump is the robot entering a block "
             "along the path; the meet rates use the planned final node. Distance: the root mean square of the log "
             "ratios to the paper's figures (0 is the paper).", "",
             "| set-up | unknown | distance | home hand seen | " + " | ".join(LABELS[k] for k in keys) + " |",
             "| --- | --- | --- | --- | " + " | ".join("---" for _ in keys) + " |",
             "| **paper** | | 0 | | " + " | ".join(cell(paper[k]) for k in keys) + " |"]
    for s in sorted(study["setups"], key=lambda s: s["distance"]):
        seen = {True: "yes", False: "**no**"}.get(s["details"].get("home_palm_seen"), "?")
        lines.append(f"| {s['name']} | {s['unknown']} | {s['distance']:.2f} | {seen} | "
                     + " | ".join(cell(s["statistics"][k]) for k in keys) + " |")
    lines += ["", f"Closest to the paper: **{study['closest']}**. Closest with the home hand in the agent's view (the "
                  f"home pose was chosen for the hand-picked camera): **{study.get('closest_with_home_palm_seen')}**.", ""]
    nodes = study.get("nodes_for_paper_density")
    if nodes:
        lines += [f"Node density: μ_e edges grow as N² on one set-up (fitted over its N set-ups: "
                  f"{', '.join(str(n) for n in nodes['from_nodes'])}); the paper's 108,718 would need N ≈ "
                  f"{nodes['nodes']:,.0f} in the hand-picked set-up (a sensitivity figure; the defaults keep N = 3000).", ""]
    lines += ["What each set-up changes from the hand-picked set-up:", ""]
    for s in study["setups"]:
        changes = ", ".join(f"`{k}` = {v}" for k, v in s["changes"].items()) or "nothing"
        lines.append(f"- {s['name']}: {changes}")
    return "\n".join(lines) + "\n"


def figure(study: dict, path) -> None:
    """Rows: set-ups (closest first); columns: statistics; colour: log ratio to the paper (0 white)."""
    keys = list(study["paper"])
    setups = sorted(study["setups"], key=lambda s: s["distance"])
    values = np.array([[log_ratio(tuple(s["statistics"][k]), tuple(study["paper"][k])) for k in keys] for s in setups])
    limit = max(1.0, float(np.nanmax(np.abs(values[np.isfinite(values)]))) if np.isfinite(values).any() else 1.0)
    fig = Figure(figsize=(10, 0.32 * len(setups) + 2.2))
    ax = fig.add_subplot()
    image = ax.imshow(np.clip(values, -limit, limit), cmap="RdBu_r", vmin=-limit, vmax=limit, aspect="auto")
    ax.set_xticks(range(len(keys)), [LABELS[k] for k in keys], rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(setups)), [f"{s['name']} ({s['distance']:.2f})" for s in setups], fontsize=7)
    ax.set_title("held-in statistics against the paper's: log(ours / paper)", fontsize=9)
    fig.colorbar(image, ax=ax, shrink=0.8)
    fig.tight_layout()
    save(fig, path)


def write_outputs(study: dict, out: str | Path) -> list[Path]:
    out = Path(out)
    paths = [write_json(out / "identify.json", study), write_atomic(out / "identify.md", markdown(study))]
    figure(study, out / "identify.png")
    return paths + [out / "identify.png"]
