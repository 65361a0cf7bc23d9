"""`pps-drake sweep`: `reproduce` for each of several seeds, in parallel, and the spread of every figure.

The paper reports one run of 40 trials; a sweep reports each figure as the mean over seeds with a 95 %
confidence interval (Student's t) and the per-seed values. Each seed runs in its own folder
(`DIR/seed-N`), independent and resumable, so a lost worker costs only its seed's current trial. Workers
are local processes by default; with `scheduler`, the seeds go to a Dask distributed cluster (the
optional extra `pip install .[cluster]`).
"""
from __future__ import annotations

import dataclasses
import multiprocessing
import os
import re
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy import stats

from pps_drake.config import RunConfig, dump_config, load_run_config_text
from pps_drake.errors import ConfigError, PpsError
from pps_drake.experiments.pool import available_cores, die_with_parent
from pps_drake.fileio import write_atomic, write_json
from pps_drake.logs import log
from pps_drake.report import paper
from pps_drake.report.uncertainty import against, binomial_interval, count_of
from pps_drake.runlock import RunLock


def parse_seeds(text: str) -> list[int]:
    """'0-9', '3' or '0,2,5-7' to a sorted list of distinct seeds."""
    seeds = set()
    for part in text.split(","):
        m = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not m or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
            raise ConfigError(f"seeds must look like 0-9 or 0,2,5-7, not {text!r}")
        seeds.update(range(int(m.group(1)), int(m.group(2) or m.group(1)) + 1))
    return sorted(seeds)


def run_seed(config_yaml: str, seed: int, out: str, until: str) -> dict:
    """One seed's reproduce, in a worker (a top-level function, so that it pickles)."""
    from pps_drake.logs import quiet_drake
    from pps_drake.pipeline import Pipeline
    quiet_drake()
    config = dataclasses.replace(load_run_config_text(config_yaml), seed=seed)
    return Pipeline(config, out, workers=1).run(until=until)  # the seeds are the parallelism


def metrics(results: dict) -> dict[str, float]:
    """The scalar figures of one run's results.json, by name (those its stages produced)."""
    out: dict[str, float] = {}
    for key in ("nodes", "chain_edges_shorter_than_mean", "heuristic_edges_added", "total_edges",
                "mean_chain_edge_length"):
        if key in results.get("exp1", {}):
            out[f"exp1.{key}"] = results["exp1"][key]
    if "exp2" in results:
        out["exp2.trajectories"] = results["exp2"]["trajectories"]
        out["exp2.bump"] = results["exp2"]["cluster_sizes"]["bump"]
        out["exp2.learned_boundary"] = results["exp2"]["learned_boundary"]
    for kind, rates in results.get("exp4", {}).get("meet_rates", {}).items():
        out.update({f"exp4.{kind}.{test}_meets": value for test, value in rates.items()})
    if "exp5" in results:
        out["exp5.placements_with_candidates"] = results["exp5"]["placements_with_candidates"]
    for name, r in results.get("reach_reliability", {}).items():
        for criterion, value in r.items():
            out[f"reach.{name}.{criterion}"] = value
    for name, g in results.get("grasp", {}).items():
        for outcome, value in g["outcomes"].items():
            out[f"grasp.{name}.{outcome}"] = value
        out[f"grasp.{name}.ground_truth_grasp"] = g["ground_truth_grasp_rate"]
        out[f"grasp.{name}.agreement"] = g["agreement"]
    for aperture, r in results.get("exp9", {}).get("apertures", {}).items():
        out[f"exp9.{aperture}.activation_rate"] = r["activation_rate"]
    if "exp11" in results:
        out["exp11.preshape_offset_px"] = results["exp11"]["preshape_offset"]["px"]
    if "exp13" in results:
        e = results["exp13"]
        out.update({f"exp13.reach.{c}": v for c, v in e["reach"].items()})
        out.update({f"exp13.{outcome}": v for outcome, v in e["outcomes"].items()})
        out["exp13.ground_truth_grasp"] = e["ground_truth_grasp_rate"]
        out["exp13.attempts_per_trial"] = e["attempts_per_trial"]
    for key, value in results.get("analysis", {}).items():
        if value is not None:
            out[f"analysis.{key}"] = value
    return {k: float(v) for k, v in out.items() if v is not None}


def paper_value(name: str) -> float | None:
    parts = name.split(".")
    if parts[0] == "exp1":
        return paper.EXPERIMENT_1.get(parts[1])
    if parts[0] == "reach" and parts[2] == "l":
        return paper.REACH_RELIABILITY[parts[1]]
    if parts[0] == "grasp" and parts[1] in paper.GRASP_OUTCOMES:
        from pps_drake.agent.grasp import OUTCOMES
        if parts[2] in OUTCOMES:
            return paper.GRASP_OUTCOMES[parts[1]][OUTCOMES.index(parts[2])]
    if parts[0] == "exp4" and parts[2].endswith("_meets"):
        from pps_drake.report.tables import paper_meet_rates
        return paper_meet_rates()["meet_rates"][parts[1]][parts[2].removesuffix("_meets")]
    if name == "exp5.placements_with_candidates":
        return paper.EXPERIMENT_5_PLACEMENTS_WITH_CANDIDATES
    if name == "exp2.trajectories":
        return paper.EXPERIMENT_2["trajectories"]
    if name == "exp2.bump":
        return paper.EXPERIMENT_2["bump"]
    if name == "exp11.preshape_offset_px":
        return paper.PRESHAPE_OFFSET_PX
    return None


def trial_counts(results: dict) -> dict[str, int]:
    """The number of trials behind each rate of `metrics` (for a pooled binomial interval)."""
    out: dict[str, int] = {}
    for name, n in results.get("reach_trials", {}).items():
        out.update({f"reach.{name}.{criterion}": n for criterion in results["reach_reliability"][name]})
    for name, g in results.get("grasp", {}).items():
        if "trials" in g:
            out.update({f"grasp.{name}.{outcome}": g["trials"] for outcome in g["outcomes"]})
            out[f"grasp.{name}.ground_truth_grasp"] = out[f"grasp.{name}.agreement"] = g["trials"]
    if "exp13" in results:
        e = results["exp13"]
        out.update({f"exp13.reach.{c}": e["trials"] for c in e["reach"]})
        out.update({f"exp13.{outcome}": e["trials"] for outcome in e["outcomes"]})
        out["exp13.ground_truth_grasp"] = e["trials"]
    for aperture, r in results.get("exp9", {}).get("apertures", {}).items():
        if "trials" in r:
            out[f"exp9.{aperture}.activation_rate"] = r["trials"]
    if "exp4" in results and "observations" in results["exp4"]:
        out.update({f"exp4.{kind}.{test}_meets": results["exp4"]["observations"]
                    for kind, rates in results["exp4"]["meet_rates"].items() for test in rates})
    return out


def spread(per_seed: dict[int, dict[str, float]], counts: dict[int, dict[str, int]] | None = None) -> dict:
    """Mean, 95 % confidence interval (Student's t over seeds) and per-seed values of every figure; for a
    rate with its trial counts, also the pooled rate over all seeds' trials with its 95 % binomial
    interval (Wilson), and where the paper's figure lies against that interval."""
    counts = counts or {}
    names = sorted({k for m in per_seed.values() for k in m})
    out = {}
    for name in names:
        values = {seed: m[name] for seed, m in per_seed.items() if name in m}
        x = np.array(list(values.values()), float)
        mean = float(x.mean())
        if len(x) >= 2:
            half = float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x)))
            interval = [mean - half, mean + half]
        else:
            interval = None
        trials = [counts.get(seed, {}).get(name) for seed in values]
        is_rate = bool(values) and all(trials)
        if is_rate and interval is not None:  # a rate's interval stays within [0, 1]
            interval = [max(0.0, interval[0]), min(1.0, interval[1])]
        out[name] = {"mean": mean, "ci95": interval, "per_seed": {str(s): v for s, v in values.items()},
                     "paper": paper_value(name)}
        if is_rate:
            successes = sum(count_of(v, n) for v, n in zip(values.values(), trials))
            pooled = binomial_interval(successes, sum(trials))
            out[name]["pooled"] = {"successes": successes, "trials": sum(trials),
                                   "rate": successes / sum(trials), "ci95": list(pooled),
                                   "paper_against": against(out[name]["paper"], pooled)}
    return out


def sweep_markdown(summary: dict, seeds: list[int]) -> str:
    lines = [f"# Sweep over seeds {', '.join(map(str, seeds))}: mean and 95 % confidence interval", "",
             "The paper reports one run (40 trials per evaluation); we report the spread over seeds: the mean "
             "with its 95 % interval over seeds (Student's t), and for a rate the pooled rate of every seed's "
             "trials with its 95 % binomial interval (Wilson), and where the paper's figure lies against it.", "",
             "| figure | mean | 95 % CI (seeds) | pooled [95 % binomial] | paper | paper against pooled | per seed |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for name, s in summary.items():
        ci = "n/a" if s["ci95"] is None else f"[{s['ci95'][0]:.3g}, {s['ci95'][1]:.3g}]"
        theirs = "" if s["paper"] is None else f"{s['paper']:.3g}"
        pooled = s.get("pooled")
        cell = "" if pooled is None else (f"{pooled['rate']:.3g} [{pooled['ci95'][0]:.3g}, {pooled['ci95'][1]:.3g}] "
                                          f"({pooled['successes']}/{pooled['trials']})")
        lines.append(f"| {name} | {s['mean']:.3g} | {ci} | {cell} | {theirs} | "
                     f"{'' if pooled is None else pooled['paper_against']} | "
                     + ", ".join(f"{v:.3g}" for v in s["per_seed"].values()) + " |")
    return "\n".join(lines) + "\n"


def sweep(config: RunConfig, seeds: list[int], out: str | Path, workers: int = 0,
          scheduler: str | None = None, until: str = "analysis") -> dict:
    """Run every seed (resumably, each in DIR/seed-N) and write sweep.json and sweep.md."""
    with RunLock(out):  # one sweep per folder; each seed's pipeline holds its own seed-N
        return _sweep(config, seeds, Path(out), workers, scheduler, until)


def _sweep(config: RunConfig, seeds: list[int], out: Path, workers: int, scheduler: str | None, until: str) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    text = dump_config(config.validate())
    write_atomic(out / "config.yaml", text)
    folders = {seed: str(out / f"seed-{seed}") for seed in seeds}
    if scheduler:
        try:
            from dask.distributed import Client
        except ImportError:
            raise PpsError("--scheduler needs Dask distributed: pip install '.[cluster]'") from None
        with Client(scheduler) as client:
            futures = client.map(run_seed, [text] * len(seeds), seeds, [folders[s] for s in seeds],
                                 [until] * len(seeds), pure=False)
            results = dict(zip(seeds, client.gather(futures)))
    else:
        workers = workers or min(len(seeds), available_cores())
        # spawn, not fork: each worker builds its own Drake systems from scratch.
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
            futures = {seed: pool.submit(run_seed, text, seed, folders[seed], until) for seed in seeds}
            results = {}
            for seed, future in futures.items():
                results[seed] = future.result()
                log.info(f"seed {seed}: done")
    return write_summary(out, results)


def write_summary(out: Path, results: dict[int, dict], **extra) -> dict:
    """OUT/sweep.json (the seeds, `extra`, every figure's spread) and OUT/sweep.md, from each seed's results."""
    seeds = list(results)
    summary = spread({seed: metrics(r) for seed, r in results.items()},
                     {seed: trial_counts(r) for seed, r in results.items()})
    write_json(out / "sweep.json", {"seeds": seeds, **extra, "figures": summary})
    write_atomic(out / "sweep.md", sweep_markdown(summary, seeds))
    return summary
