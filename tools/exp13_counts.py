"""Exp 13 runs side by side, placement by placement, from their records (exp13/exp13.json).

    python tools/exp13_counts.py RUN_DIR [RUN_DIR ...]

For each `reproduce` folder: the placements ending in a grasp by the agent and by Drake, the first
attempts and the retries that grasped (Drake), attempts a placement, the placements Drake has failing, and
those where the agent's last verdict (grasp or not) is not Drake's, so that two variants on the same seed
show where they part; then how the first attempts and the retries ended by Drake (the five-way outcome).
"""
import argparse
from collections import Counter
from pathlib import Path

from exp13_folder import exp13_part


def counts(run: Path) -> dict:
    placements = exp13_part(run)["placements"]
    verdicts = [[a["grasp"] for a in p["attempts"]] for p in placements]
    retries = [g for v in verdicts for g in v[1:]]
    first_outcomes, retry_outcomes = Counter(v[0]["truth"] for v in verdicts), Counter(g["truth"] for g in retries)
    return {"placements": len(placements),
            "agent": sum(v[-1]["agent"] == "grasp" for v in verdicts),
            "drake": sum(v[-1]["truth"] == "grasp" for v in verdicts),
            "first_attempts": first_outcomes["grasp"],
            "retries": len(retries), "retries_grasped": retry_outcomes["grasp"],
            "attempts_per_placement": sum(map(len, verdicts)) / max(len(verdicts), 1),
            "failed": [p["placement_index"] for p, v in zip(placements, verdicts) if v[-1]["truth"] != "grasp"],
            "disagreeing": [p["placement_index"] for p, v in zip(placements, verdicts)
                            if (v[-1]["agent"] == "grasp") != (v[-1]["truth"] == "grasp")],
            "first_outcomes": first_outcomes, "retry_outcomes": retry_outcomes}


def outcomes(counted: Counter) -> str:
    """A five-way tally, likeliest first ("grasp 2, bump 1"), or "none"."""
    return ", ".join(f"{k} {n}" for k, n in sorted(counted.items(), key=lambda kn: (-kn[1], kn[0]))) or "none"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+")
    args = parser.parse_args()
    for run in args.runs:
        c = counts(run)
        print(f"{run}: agent {c['agent']}, Drake {c['drake']} of {c['placements']}; first attempts {c['first_attempts']}; "
              f"retries {c['retries_grasped']} of {c['retries']}; {c['attempts_per_placement']:.2f} attempts a "
              f"placement; failing by Drake {c['failed']}; verdicts disagreeing {c['disagreeing']}")
        print(f"  by Drake: first attempts {outcomes(c['first_outcomes'])}; retries {outcomes(c['retry_outcomes'])}")


if __name__ == "__main__":
    main()
