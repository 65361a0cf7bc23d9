"""Wall time of an Exp 13 trial against an Exp 12 trial, both in this process, one after the other.

    python benchmarks/bench_exp13.py RUN_DIR [--placements 10]

RUN_DIR is a finished `reproduce` folder (its exp13/ included). Exp 12's trials are replays of its final
plans (grasp/grasp.json, reflex on). Exp 13's first attempts on the same placements are planned again, the
servo's moves included (without grown nodes, as in the first wave); then the run's retries of each
placement are replayed, so that a placement's time is that of all its attempts. Each first attempt is
also run as the paper's agent judges a change (turning home at its own hand in front of the block, then
running again past it: `Plan.past_own_hand` off), for the speed-up of judging it past the hand. After
one trial of each that builds the worlds, it prints the median wall times, their ratios to Exp 12's, the
median planning time of a first attempt, and how many outcomes match the run's. Where the time goes
(`parts`): for Exp 12's trials and Exp 13's first attempts, the median wall seconds of each part of a trial
(`TrialWorld.move_times`: the first percept at home, the way in, the way home with what the hand carries,
the hold at home; Exp 13's planning), its simulated seconds, and the first attempts' medians by their
outcome (a grasp carries the block home and holds it there; the others do not).

    python benchmarks/bench_exp13.py RUN_DIR --base COMMIT [--base-run BASE_DIR]

measures the same twice, one after the other, each in its own process: with the code at COMMIT
(`git archive` into a temporary folder, first on the path) on BASE_DIR (a folder that code made, if its
config differs; RUN_DIR by default), then with this checkout on RUN_DIR; it prints both and the speed-up of
each median (COMMIT's time over this checkout's).
"""
import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pps_drake.agent.approach import GrownNodes, Ingredients
from pps_drake.agent.graph import PPSGraph
from pps_drake.agent.policies import replay_plan
from pps_drake.config import load_run_config_text
from pps_drake.experiments.exp13 import REST_S
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.runner import Exp13Choice, FixedPlan, TrialJob, TrialRunner
from pps_drake.experiments.sets import evaluation_placement_key
from pps_drake.logs import quiet_drake


class TimedExp13Choice(Exp13Choice):
    """Exp 13's planner, its planning timed (the servo's rendered moves included); with `past_own_hand`
    False, its plans judge a change as Exps 3-12 do."""
    planning: list = []
    past_own_hand: bool = True

    def build(self, runner: TrialRunner):
        choose = super().build(runner)

        def timed_choose(objects):
            start = time.perf_counter()
            plan = choose(objects)
            if self.past_own_hand:  # the first pass's plans only: the second plans the same again
                TimedExp13Choice.planning.append(time.perf_counter() - start)
            return dataclasses.replace(plan, past_own_hand=self.past_own_hand)
        return timed_choose


class PaperChangeExp13Choice(TimedExp13Choice):
    past_own_hand = False


PARTS = ("home", "way in", "way home", "hold")


def parts_of(move_times: list) -> dict:
    """A trial's wall and simulated seconds per part (`TrialWorld.move_times`)."""
    return {**{part: sum(m.wall_s for m in move_times if m.part == part) for part in PARTS},
            **{f"{part} simulated": sum(m.simulated_s for m in move_times if m.part == part) for part in PARTS}}


def median_parts(rows: list[dict]) -> dict:
    """The median of each part over trials (medians do not add up to the median trial)."""
    return {k: round(float(np.median([r[k] for r in rows])), 3) for k in rows[0]} if rows else {}


def timed(runner: TrialRunner, job: TrialJob) -> tuple[dict, float]:
    start = time.perf_counter()
    record = runner(job)
    return record, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--placements", type=int, default=10)
    parser.add_argument("--base", help="an older commit to measure against, in the same run")
    parser.add_argument("--base-run", type=Path, help="with --base: the folder that commit's code made")
    args = parser.parse_args()
    if args.base:
        return against_base(args)
    quiet_drake()
    config = load_run_config_text((args.run / "config.yaml").read_text())
    graph = PPSGraph.load(args.run / "graph.npz")
    grasp = json.loads((args.run / "grasp" / "grasp.json").read_text())
    exp13 = json.loads((args.run / "exp13" / "exp13.json").read_text())["exp13"]
    boundary = exp13["learned"]["boundary"]
    color = config.reach.target_block
    runner = TrialRunner(config, graph)

    def verdict(record: dict) -> str:
        return score(record, boundary, config.grasp.reflex_drop_percent, color, graph)["agent"]

    def exp12_job(i: int) -> TrialJob:
        record = grasp["exp12"]["records"][i]
        return TrialJob(f"exp12/{i}", evaluation_placement_key(config.seed, i), (color,), True, FixedPlan(replay_plan(record)),
                        record["commanded_aperture"])

    def exp13_job(i: int, grown: dict, choice: type = TimedExp13Choice) -> TrialJob:
        policy = choice(exp13["learned"]["exp4_property"], config.exp13, Ingredients(), grown,
                        config.grasp.reflex_drop_percent, color)
        return TrialJob(f"exp13/{i}", evaluation_placement_key(config.seed, i), (color,), True, policy, 100.0)

    placements = exp13["placements"][: args.placements]
    no_grown = GrownNodes().to_dict()
    runner(exp12_job(0))
    runner(exp13_job(0, no_grown))  # the worlds, and the agent's own world for its moves
    TimedExp13Choice.planning.clear()
    sights = getattr(runner.jacobians().prober, "_sights", {})  # code without the prober's cache: none
    exp12_times, exp13_times, paper_change_times, per_placement, same12, same13 = [], [], [], [], 0, 0
    world = runner.world((color,), True)
    parts12, parts13 = [], []
    for p in placements:
        i = p["placement_index"]
        record, wall = timed(runner, exp12_job(i))
        exp12_times.append(wall)
        parts12.append(parts_of(getattr(world, "move_times", [])))  # code before move_times: none
        same12 += verdict(record) == grasp["exp12"]["records"][i]["grasp"]["agent"]
        seen_before = dict(sights)
        record, wall = timed(runner, exp13_job(i, no_grown))
        exp13_times.append(wall)
        parts13.append({"planning": TimedExp13Choice.planning[-1], **parts_of(getattr(world, "move_times", [])),
                        "grasped": verdict(record) == "grasp", "wall": wall})
        # the run's first attempt was planned with the nodes grown before it: the same only in the first wave
        same13 += verdict(record) == p["attempts"][0]["grasp"]["agent"]
        previous, total = record, wall
        # The second pass plans what the first just planned: it starts from what the agent's own world had
        # seen before the first (`SmallMoveProber.sight`), not from the first's looks.
        seen_after = dict(sights)
        sights.clear()
        sights.update(seen_before)
        paper_change_times.append(timed(runner, exp13_job(i, no_grown, PaperChangeExp13Choice))[1])
        sights.clear()
        sights.update(seen_after)
        for attempt in p["attempts"][1:]:  # the run's retries, replayed from where the last one left the block
            poses = tuple(sorted((c, tuple(q)) for c, q in previous["block_poses_after"].items()))
            job = TrialJob(f"exp13/{i}/retry", evaluation_placement_key(config.seed, i), (color,), True,
                           FixedPlan(replay_plan(attempt)), 100.0, start_poses=poses, rest_s=REST_S)
            previous, wall = timed(runner, job)
            total += wall
        per_placement.append(total)
    median12, median13 = float(np.median(exp12_times)), float(np.median(exp13_times))
    import pps_drake
    print(json.dumps({"code": str(Path(pps_drake.__file__).parent), "placements": len(placements),
                      "exp12_trial_median_s": round(median12, 3), "exp13_first_attempt_median_s": round(median13, 3),
                      "ratio_first_attempt": round(median13 / median12, 2),
                      "exp13_first_attempt_paper_change_median_s": round(float(np.median(paper_change_times)), 3),
                      "speed_up_judging_change_past_the_hand": round(float(np.median(paper_change_times)) / median13, 2),
                      "exp13_planning_median_s": round(float(np.median(TimedExp13Choice.planning)), 3),
                      "exp13_placement_median_s": round(float(np.median(per_placement)), 3),
                      "ratio_placement": round(float(np.median(per_placement)) / median12, 2),
                      "exp12_outcomes_as_in_the_run": same12, "exp13_first_outcomes_as_in_the_run": same13,
                      "parts": where_the_time_goes(parts12, parts13)}, indent=2))


def where_the_time_goes(parts12: list[dict], parts13: list[dict]) -> dict:
    """Median seconds of each part of Exp 12's trials and of Exp 13's first attempts, the latter also by
    their outcome."""
    def rows(grasped: bool | None) -> list[dict]:
        return [{k: v for k, v in r.items() if k != "grasped"} for r in parts13
                if grasped is None or r["grasped"] == grasped]
    split = {}
    for name, grasped in (("grasped", True), ("not_grasped", False)):
        chosen = rows(grasped)
        split[name] = {"first_attempts": len(chosen), **median_parts(chosen)}
    return {"exp12_trial": median_parts(parts12), "exp13_first_attempt": median_parts(rows(None)),
            "exp13_first_attempt_by_outcome": split}


def against_base(args) -> None:
    """This benchmark with the code at `args.base`, then with this checkout, each in a child process."""
    import base_code
    base = base_code.extract(args.base, Path(tempfile.mkdtemp(prefix="bench-exp13-")) / "base")
    runs = {}
    for name, path, run in (("base", base, args.base_run or args.run), ("now", base_code.REPO, args.run)):
        child = [sys.executable, __file__, str(run), "--placements", str(args.placements)]
        out = subprocess.run(child, check=True, capture_output=True, text=True,
                             env={**os.environ, "PYTHONPATH": str(path)}).stdout
        runs[name] = json.loads(out)
        if not runs[name]["code"].startswith(str(path)):
            sys.exit(f"the {name} run imported {runs[name]['code']}, not the code under {path}")
    medians = [k for k, v in runs["now"].items() if k.endswith("_s") and isinstance(v, float)]
    print(json.dumps({"base": args.base, "base_run_dir": str(args.base_run or args.run), "run_dir": str(args.run),
                      "base_run": runs["base"], "this_checkout": runs["now"],
                      "speed_up": {k: round(runs["base"][k] / runs["now"][k], 2) for k in medians}}, indent=2))


if __name__ == "__main__":
    main()
