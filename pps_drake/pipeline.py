"""`pps-drake reproduce`: the whole developmental sequence, Experiment 1 through 12, Experiment 13 (beyond
the paper) and the analysis.

Stages, each in its own place under the output folder:

    babble    graph.npz (+ summary, figures)      Exp 1
    reach     reach/                               Exps 2-7
    grasp     grasp/                               Exps 8-12
    exp13     exp13/                               Exp 13, beyond the paper
    analysis  analysis/                            the ground-truth study

A stage writes `<stage>.stage.json` when it ends: the fingerprint of its inputs (its part of the config,
the seed, the model files' digest, the digests of the files it read), the digest of the code that ran it
and its wall time. On a rerun a stage whose fingerprint is unchanged is skipped (with a warning if other
code made it); a changed one starts over (its stale checkpoint removed), and so does an unfinished one
whose checkpoint other code began, so that a stage's records all come from one code.
Inside a stage the checkpoints of babble, reach, grasp and exp13 keep the work done, so an interrupt loses
at most the trial in progress. `results.json` holds every figure of `report.md`; it depends only on the
config and seed (timings and versions live in `stages.json`), so the same config gives the same file.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import time
from collections.abc import Callable
from importlib import resources
from importlib.metadata import version
from pathlib import Path

from pps_drake.config import RunConfig, dump_config, load_run_config, stage_fingerprint
from pps_drake.errors import ConfigError
from pps_drake.experiments.sets import GRASP_SETS, REACH_SETS
from pps_drake.fileio import write_atomic, write_json
from pps_drake.logs import log
from pps_drake.runlock import RunLock
from pps_drake.sim.models import models_dir

STAGES = ("babble", "reach", "grasp", "exp13", "analysis")
PROFILES = ("quick", "paper", "handpicked")


def profile_path(name: str) -> Path:
    """The YAML file of a packaged profile (copy it to edit: `--config FILE`)."""
    if name not in PROFILES:
        raise ConfigError(f"unknown profile {name!r}; choose from {', '.join(PROFILES)}")
    return Path(str(resources.files("pps_drake") / "profiles" / f"{name}.yaml"))


def load_profile(profile: str | None = None, config_file: str | Path | None = None, seed: int | None = None) -> RunConfig:
    """A config file or a named profile (default quick), not both; the seed overrides either's."""
    if profile and config_file:
        raise ConfigError("give --profile or --config, not both (a config file holds a whole profile)")
    config = load_run_config(config_file if config_file else profile_path(profile or "quick"))
    return (dataclasses.replace(config, seed=seed) if seed is not None else config).validate()


def file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def models_digest(root: Path | None = None) -> str:
    """One digest of every file of the model package (default: the one this code loads): the world's
    geometry and physics are an input of every stage."""
    root = models_dir() if root is None else root
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def code_digest(root: Path | None = None) -> str:
    """One digest of every Python source file of this package (default: the one running): the code that
    makes a stage's records."""
    root = Path(__file__).parent if root is None else root
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def versions() -> dict:
    import cv2
    import numpy
    import scipy
    return {"drake": version("drake"), "numpy": numpy.__version__, "scipy": scipy.__version__,
            "opencv": cv2.__version__, "pps_drake": version("pps-drake"), "pps_drake code": code_digest()[:12]}


class Pipeline:
    def __init__(self, config: RunConfig, out: str | Path, progress: Callable[[str, int, int], None] | None = None,
                 workers: int = 0):
        """`workers`: processes for the trials (0: one per core). The results do not depend on it."""
        self.config = config.validate()
        self.workers = workers
        self.out = Path(out)
        self.progress = progress or (lambda *a: None)
        self.paths = {"graph": self.out / "graph.npz", "reach": self.out / "reach", "grasp": self.out / "grasp",
                      "exp13": self.out / "exp13", "analysis": self.out / "analysis"}

    # ---- stage bookkeeping ------------------------------------------------------------------------
    def _stamp(self, stage: str) -> Path:
        return self.out / f"{stage}.stage.json"

    def _fingerprint(self, stage: str) -> str:
        fingerprint, p = stage_fingerprint(self.config, stage) + f"models {models_digest()}\n", self.paths
        if stage == "babble":
            return fingerprint
        fingerprint += f"graph {file_digest(p['graph'])}"
        if stage in ("grasp", "exp13"):
            fingerprint += f" reach {file_digest(p['reach'] / 'reach.json')}"
        return fingerprint

    def _saved(self, stage: str) -> dict:
        try:
            return json.loads(self._stamp(stage).read_text())
        except (OSError, ValueError):
            return {}

    def _clear(self, stage: str) -> None:
        """A stage whose inputs changed starts over: remove what it left (its checkpoint above all)."""
        p = self.paths
        if stage == "babble":
            for f in self.out.glob("graph*"):
                f.unlink()
        else:
            shutil.rmtree(p[stage], ignore_errors=True)

    def run(self, until: str = "analysis") -> dict:
        if until not in STAGES:
            raise ConfigError(f"unknown stage {until!r}; choose from {', '.join(STAGES)}")
        with RunLock(self.out):  # one writer per run folder
            return self._run(until)

    def _run(self, until: str) -> dict:
        self.out.mkdir(parents=True, exist_ok=True)
        write_atomic(self.out / "config.yaml", dump_config(self.config))
        timings, code = {}, code_digest()
        for stage in STAGES[: STAGES.index(until) + 1]:
            fingerprint = self._fingerprint(stage)
            saved = self._saved(stage)
            made_by = saved.get("code")  # None in stamps written before the code was recorded
            other_code = made_by is not None and made_by != code
            if saved.get("fingerprint") == fingerprint and saved.get("complete"):
                skipped = f"{stage}: inputs unchanged, skipped (took {saved['wall_time_s']:.0f} s)"
                if other_code:
                    log.warning(f"{skipped}; made by other code (pps_drake code {made_by[:12]}, this is {code[:12]}):"
                                f" remove {self._stamp(stage)} to run it with this code")
                else:
                    log.info(skipped)
                timings[stage] = {"wall_time_s": saved["wall_time_s"], "skipped": True, "code": made_by}
                continue
            if saved and saved.get("fingerprint") != fingerprint:  # ran before with other inputs: start over
                self._clear(stage)
            elif saved and other_code:  # unfinished: its checkpoint's records would mix two codes
                log.warning(f"{stage}: its checkpoint was begun by other code (pps_drake code {made_by[:12]}, this is "
                            f"{code[:12]}): the stage starts over")
                self._clear(stage)
            # An interrupted stage with the same inputs and code resumes from its own checkpoint.
            write_json(self._stamp(stage), {"fingerprint": fingerprint, "code": code, "complete": False})
            start = time.perf_counter()
            getattr(self, f"_{stage}")()
            wall = time.perf_counter() - start
            write_json(self._stamp(stage), {"fingerprint": fingerprint, "code": code, "complete": True,
                                            "wall_time_s": wall})
            timings[stage] = {"wall_time_s": wall, "skipped": False, "code": code}
            log.info(f"{stage}: done in {wall:.0f} s")
        results = collect_results(self.out, self.config)
        write_json(self.out / "results.json", results)
        current = versions()  # once: it digests the package's sources
        write_json(self.out / "stages.json", {"stages": timings, "versions": current})
        from pps_drake.report.tables import report_markdown
        write_atomic(self.out / "report.md", report_markdown(results, timings, current))
        return results

    # ---- the stages -------------------------------------------------------------------------------
    def _babble(self) -> None:
        from pps_drake.experiments.babble import babble
        from pps_drake.report.figures import figure_3a, figure_3b
        from pps_drake.sim.ground_truth import GroundTruth
        graph_path = self.paths["graph"]
        write_atomic(graph_path.with_name("graph.config.yaml"), dump_config(self.config))
        graph = babble(self.config, graph_path, progress_callback=lambda d, t: self.progress("exp1", d, t))
        write_json(graph_path.with_name("graph.summary.json"), graph.summary())
        figure_3a(graph, graph_path.with_name("graph.fig3a.png"))
        figure_3b(graph, GroundTruth(self.config.world), graph_path.with_name("graph.fig3b.png"))

    def _reach(self) -> None:
        from pps_drake.agent.graph import PPSGraph
        from pps_drake.experiments.reach_experiments import ReachExperiments
        from pps_drake.report.stages import write_reach_outputs
        graph = PPSGraph.load(self.paths["graph"])
        results = ReachExperiments(self.config, graph, self.paths["reach"], self.progress, self.workers).run()
        write_reach_outputs(results, self.paths["reach"], self.config)

    def _grasp(self) -> None:
        from pps_drake.agent.graph import PPSGraph
        from pps_drake.experiments.grasp_experiments import GraspExperiments
        from pps_drake.report.stages import write_grasp_outputs
        graph = PPSGraph.load(self.paths["graph"])
        reach_results = json.loads((self.paths["reach"] / "reach.json").read_text())
        results = GraspExperiments(self.config, graph, reach_results, self.paths["grasp"], self.progress,
                                   self.workers).run()
        write_grasp_outputs(results, self.paths["grasp"], self.config)

    def _exp13(self) -> None:
        from pps_drake.agent.graph import PPSGraph
        from pps_drake.experiments.exp13 import Exp13Experiment
        from pps_drake.report.stages import write_exp13_outputs
        graph = PPSGraph.load(self.paths["graph"])
        reach_results = json.loads((self.paths["reach"] / "reach.json").read_text())
        results = Exp13Experiment(self.config, graph, reach_results, self.paths["exp13"], self.progress,
                                  self.workers).run()
        write_exp13_outputs(results, self.paths["exp13"], self.config)

    def _analysis(self) -> None:
        from pps_drake.analysis.study import analyze
        a = self.config.analysis
        analyze(self.paths["graph"], self.paths["analysis"], perception_nodes=a.perception_nodes,
                probe_nodes=a.probe_nodes)


def _read(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.exists() else None


def collect_results(out: Path, config: RunConfig) -> dict:
    """Every figure the report shows, from the stages' own result files (those that have run)."""
    from pps_drake.report.tables import exp4_meet_rates, placements_with_candidates
    results: dict = {"seed": config.seed, "config": dump_config(config)}
    summary = _read(out / "graph.summary.json")
    if summary:  # its wall time goes to stages.json: results.json holds only what the seed and config decide
        results["exp1"] = {k: v for k, v in summary.items() if k != "wall_seconds"}
    reach = _read(out / "reach" / "reach.json")
    if reach:
        e2 = reach["exp2"]
        results["exp2"] = {k: e2[k] for k in ("trajectories", "cluster_sizes", "centroids", "learned_boundary",
                                             "separated")}
        results["exp2"]["iou_values"] = len(e2["iou_values"])
        results["exp4"] = {**reach["exp4"], **exp4_meet_rates(reach["exp4"]["tables"])}
        results["exp5"] = {"placements_with_candidates": placements_with_candidates(reach["exp5"]["trials"]),
                           "placements": len(reach["exp5"]["trials"])}
        results["fig5"] = {k: reach["fig5"][k] for k in ("thresholds", "table", "chosen_feature")}
        results["reach_reliability"] = {n: reach[n]["reliability"] for n in REACH_SETS}
        results["reach_trials"] = {n: len(reach[n]["trials"]) for n in REACH_SETS}
    grasp = _read(out / "grasp" / "grasp.json")
    if grasp:
        results["grasp"] = {n: {k: grasp[n][k] for k in ("trials", "outcomes", "ground_truth_grasp_rate", "activation_rate",
                                                         "agreement", "grasp_agreement", "disagreements")} for n in GRASP_SETS}
        results["exp9"] = grasp["exp9"]
        results["exp10"] = {k: grasp["exp10"][k] for k in ("criterion", "trajectories", "activations", "agrees_with_paper")}
        results["exp11"] = {"preshape_offset": grasp["exp11"]["preshape_offset"]}
        results["exp12"] = {"examples": len(grasp["exp12"]["examples"]), "rounds": grasp["exp12"]["rounds"]}
    exp13 = _read(out / "exp13" / "exp13.json")
    if exp13:  # wall times stay in exp13.json: they are not the seed's and config's
        e = exp13["exp13"]
        results["exp13"] = {k: e[k] for k in ("trials", "reach", "outcomes", "truth_outcomes", "ground_truth_grasp_rate",
                                              "agreement_with_truth", "grasp_agreement", "attempts_per_trial",
                                              "disagreements", "grown_nodes", "ablation")}
    analysis = _read(out / "analysis" / "analysis.json")
    if analysis:
        j = analysis["jacobian"]
        results["analysis"] = {
            "paper_rel_error_p50": j["paper"]["rel_frobenius_error"]["p50"],
            "oracle_rel_error_p50": j["oracle"]["rel_frobenius_error"]["p50"],
            "small_moves_rel_error_p50": j.get("small_moves", {}).get("rel_frobenius_error", {}).get("p50"),
            "chain_edges_safe": analysis["edges"]["chain_safe_fraction"],
            "heuristic_edges_safe": analysis["edges"]["heuristic_safe_fraction"],
            "palm_iou_p50": analysis["perception"]["palm_iou"].get("p50"),
        }
    return results
