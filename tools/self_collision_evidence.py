"""Exp 13 attempts whose moves off the graph ask the robot into its own body, by Drake's kinematics.

    python tools/self_collision_evidence.py RUN_DIR [RUN_DIR ...]

For each attempt of each `reproduce` folder: whether any configuration of its plan off the graph (the
servo's goals and the lift, `extra` and `carry`) puts the arm into the robot's own body (its links, torso
or pedestal; `GroundTruth.self_collision_free`), and how it ended by Drake. In the dynamic world such a
move stops against the body, short of the goal. The graph's own nodes were checked when babbling made
them. Drake only scores.
"""
import argparse
from collections import Counter
from pathlib import Path

import numpy as np
from exp13_folder import exp13_part

from pps_drake.config import load_run_config
from pps_drake.logs import quiet_drake
from pps_drake.sim.ground_truth import GroundTruth


def tally(run: Path) -> tuple[Counter, list[str]]:
    """(Counter of (into its body, Drake's outcome) over the attempts, the attempts named P/A that were)."""
    exp13 = exp13_part(run)
    quiet_drake()
    truth = GroundTruth(load_run_config(run / "config.yaml").world)
    counts, named = Counter(), []
    for p in exp13["placements"]:
        for a in p["attempts"]:
            into = any(not truth.self_collision_free(np.asarray(q, float)) for q in a["extra"] + a.get("carry", []))
            counts[(into, a["grasp"]["truth"])] += 1
            if into:
                named.append(f"{p['placement_index']}/{a['attempt']}")
    return counts, named


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    args = parser.parse_args()
    for run in args.runs:
        counts, named = tally(run)
        into = sum(n for (i, _), n in counts.items() if i)
        total = sum(counts.values())
        grasped = {i: counts[(i, "grasp")] for i in (True, False)}
        print(f"{run}: {into} of {total} attempts ask the arm into the robot's body, {grasped[True]} of them grasp "
              f"(Drake); the other {total - into}, {grasped[False]}")
        if named:
            print(f"  {' '.join(named)}")


if __name__ == "__main__":
    main()
