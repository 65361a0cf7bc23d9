"""Two `reproduce` folders of the same seed and profile, trial by trial: did a physics change keep the outcomes?

    python tools/compare_runs.py OLD_RUN NEW_RUN

For every trial both runs hold under the same key (Exp 2's trajectories, Exps 3-7's evaluations, every
grasp-stage trial with Exp 9's apertures and Exp 12's w2 searches; read from each stage's checkpoint and
its results file), it compares the agent's outcome (reach: Fig. 7's l and m, and the truth's r; grasp:
the five-way outcome, and the truth's) and whether the two trials followed the same plan. For every rate
of results.json it says whether the new value lies in the 95 % binomial interval (Clopper-Pearson) of
the old one.
"""
import argparse
import json
import sys
from pathlib import Path

from scipy.stats import binomtest

from pps_drake.experiments.checkpoint import read_trial_records

REACH_SETS = ("exp3", "exp5", "exp6", "exp7")


def load(run: Path, stage: str) -> dict:
    path = run / stage / f"{stage}.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def checkpointed(run: Path, stage: str) -> dict:
    """The trials of a stage, from its checkpoint: the journal (`NAME.checkpoint.jsonl`), or the older
    single JSON file with this layout's flat keys or the older still {set: list or {index: record}} form."""
    journal = run / stage / f"{stage}.checkpoint.jsonl"
    if journal.is_file():
        return read_trial_records(journal)
    path = run / stage / f"{stage}.checkpoint.json"
    if not path.is_file():
        return {}
    records = json.loads(path.read_text())["records"]
    out = {}
    for key, value in records.items():
        if isinstance(value, list):
            out.update({f"{key}/{i}": r for i, r in enumerate(value)})
        elif "/" in key:
            out[key] = value
        else:
            out.update({f"{key}/{i}": r for i, r in value.items()})
    return out


def reach_trials(reach: dict) -> dict:
    out = {f"exp2/{i}": r for i, r in enumerate(reach.get("exp2", {}).get("records", []))}
    for name in REACH_SETS:
        out.update({f"{name}/{i}": r for i, r in enumerate(reach.get(name, {}).get("trials", []))})
    return out


def grasp_trials(grasp: dict) -> dict:
    return {r["key"]: r for value in grasp.values() if isinstance(value, dict)
            for r in value.get("records", []) if "key" in r}


def plan(record: dict) -> str:
    return json.dumps([record.get("path"), record.get("q_f_star"), record.get("w2"), record.get("commanded_aperture")])


def reach_outcome(record: dict, boundary: float) -> tuple:
    """Fig. 7's l, m, r where scored; for Exp 2, each block's bump as the agent sees it (IOU under the
    boundary) and as the truth has it (contact that moved it)."""
    if "outcome" in record:
        o = record["outcome"]
        return o["l"], o["m"], o["r"]
    truth = record["ground_truth"]
    return (tuple(v < boundary for v in record["ious"]),
            tuple(truth[c]["robot_contact"] and truth[c]["moved"] for c in sorted(truth)))


def rate_check(old: float, new: float, n: int) -> dict:
    k = round(old * n)
    low, high = binomtest(k, n).proportion_ci(0.95)
    return {"old": old, "new": new, "n": n, "interval": [round(low, 4), round(high, 4)], "inside": low <= new <= high}


def compare(old_run: Path, new_run: Path) -> dict:
    old_reach, new_reach = load(old_run, "reach"), load(new_run, "reach")
    boundary = old_reach.get("exp2", {}).get("learned_boundary", 0.5)  # 0.5: about the learned ones, if unfinished
    sections = {}
    for stage, trials, outcome in (
            ("reach", reach_trials, lambda r: reach_outcome(r, boundary)),
            ("grasp", grasp_trials, lambda r: (r["grasp"]["agent"], r["grasp"]["truth"]))):
        # the checkpoint holds every trial run (Exp 9's apertures and Exp 12's w2 searches too); a
        # finished stage's file, the trials it reports
        old = {**checkpointed(old_run, stage), **trials(load(old_run, stage))}
        new = {**checkpointed(new_run, stage), **trials(load(new_run, stage))}
        both = sorted(set(old) & set(new))
        same_plan = [k for k in both if plan(old[k]) == plan(new[k])]
        differ = [k for k in same_plan if outcome(old[k]) != outcome(new[k])]
        sections[stage] = {"trials_old": len(old), "trials_new": len(new), "in_both": len(both),
                           "same_plan": len(same_plan), "same_outcome": len(same_plan) - len(differ),
                           "identical_fraction": round((len(same_plan) - len(differ)) / max(len(same_plan), 1), 4),
                           "differ": {k: {"old": outcome(old[k]), "new": outcome(new[k])} for k in differ}}
    rates = {}
    for name in REACH_SETS:
        if name in old_reach and name in new_reach:
            n = len(old_reach[name]["trials"])
            for c in "lmr":
                rates[f"{name}.{c}"] = rate_check(old_reach[name]["reliability"][c], new_reach[name]["reliability"][c], n)
    old_grasp, new_grasp = load(old_run, "grasp"), load(new_run, "grasp")
    for name, value in old_grasp.items():
        if isinstance(value, dict) and "outcomes" in value and name in new_grasp:
            for outcome, share in value["outcomes"].items():
                rates[f"{name}.{outcome}"] = rate_check(share, new_grasp[name]["outcomes"][outcome], value["trials"])
    new_apertures = new_grasp.get("exp9", {}).get("apertures", {})
    for aperture, value in old_grasp.get("exp9", {}).get("apertures", {}).items():
        if aperture in new_apertures:
            for outcome, share in value["outcomes"].items():
                rates[f"exp9.{aperture}.{outcome}"] = rate_check(share, new_apertures[aperture]["outcomes"][outcome],
                                                                value["trials"])
            rates[f"exp9.{aperture}.activation_rate"] = rate_check(
                value["activation_rate"], new_apertures[aperture]["activation_rate"], value["trials"])
    return {"stages": sections, "rates": rates, "rates_inside": sum(r["inside"] for r in rates.values()),
            "rates_total": len(rates)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    args = parser.parse_args()
    print(json.dumps(compare(args.old, args.new), indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
