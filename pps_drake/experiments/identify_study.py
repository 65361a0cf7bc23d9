"""The set-up study behind `pps-drake identify`: candidate set-ups, each babbled and measured on the held-in
statistics (`identify.py`), on worker processes, each set-up resumable in its own folder.

A grid is a YAML file of set-ups, each a name, the unknown it varies (a label for the tables and the
figure) and a RunConfig holding only the fields it changes (Drake's typed YAML fills in the rest):

    setups:
      - name: camera 30 deg
        unknown: camera
        config: {world: {camera: {fov_y_degrees: 30.0}}}

Without a grid, `default_grid()`: the hand-picked set-up the study started from, each unknown alone over
physically defensible values, then a small joint grid. Its closest set-up became the defaults.
Every set-up's changes are told from the hand-picked one's.

(No `from __future__ import annotations` here: Drake's YAML reads the dataclasses' real field types.)
"""
import dataclasses
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from pps_drake.config import RunConfig, dump_config, load_run_config_text
from pps_drake.errors import ConfigError, PpsError
from pps_drake.experiments.identify import EXP2_TRAJECTORIES, distance, held_in_statistics, paper_statistics
from pps_drake.experiments.pool import TrialPool
from pps_drake.fileio import write_atomic, write_json
from pps_drake.report import paper


@dataclass
class SetupSpec:
    name: str = ""
    unknown: str = ""
    config: RunConfig = field(default_factory=RunConfig)


@dataclass
class SetupGrid:
    setups: list[SetupSpec] = field(default_factory=list)


def with_changes(config: RunConfig, changes: dict) -> RunConfig:
    """`config` with dotted fields replaced, e.g. {"world.camera.fov_y_degrees": 30.0}."""
    for dotted, value in changes.items():
        *parents, leaf = dotted.split(".")
        chain = [config]
        for name in parents:
            chain.append(getattr(chain[-1], name))
        updated = dataclasses.replace(chain[-1], **{leaf: value})
        for parent, name in zip(reversed(chain[:-1]), reversed(parents)):
            updated = dataclasses.replace(parent, **{name: updated})
        config = updated
    return config


# The set-up chosen by hand before the study (the profile `handpicked`): the study's starting point, so that
# the built-in grid stays the same study whatever the defaults.
HANDPICKED = {"world.camera.position": [0.25, 0.05, 2.05], "world.camera.fov_y_degrees": 45.0}


def study_base() -> RunConfig:
    """The hand-picked set-up: the defaults with the camera chosen by hand."""
    return with_changes(RunConfig(), HANDPICKED)


# Each unknown alone: the values a real Baxter set-up and sensor allow (see the fields' comments in config.py).
CLOSER_CAMERA = {"world.camera.position": [0.40, 0.05, 1.55], "world.camera.look_at": [0.85, 0.05, 0.78]}
ONE_AT_A_TIME = {
    "camera": [("camera 30 deg", {"world.camera.fov_y_degrees": 30.0}),
               ("camera 60 deg", {"world.camera.fov_y_degrees": 60.0}),
               ("camera closer", CLOSER_CAMERA),
               ("camera closer, 55 deg", {**CLOSER_CAMERA, "world.camera.fov_y_degrees": 55.0}),
               ("camera lower, 50 deg", {"world.camera.position": [0.55, 0.05, 1.40], "world.camera.fov_y_degrees": 50.0})],
    "depth range": [("depth from 0.5 m (Kinect)", {"world.camera.z_near": 0.5}),
                    ("depth from 0.8 m", {"world.camera.z_near": 0.8})],
    "table": [("table at x 0.75", {"world.scene.table_xy": [0.75, 0.0]}),
              ("table at x 1.0 (published)", {"world.scene.table_xy": [1.0, 0.0]}),
              ("table top 0.70 m", {"world.scene.table_top_z": 0.70}),
              ("table top 0.85 m", {"world.scene.table_top_z": 0.85}),
              ("table at y 0.2", {"world.scene.table_xy": [0.88, 0.2]})],
    "blocks": [("blocks 5 x 5 x 15 cm", {"world.scene.block_size": [0.05, 0.05, 0.15]}),
               ("blocks 3.5 x 3.5 x 15 cm", {"world.scene.block_size": [0.035, 0.035, 0.15]}),
               ("blocks 5 x 5 x 11 cm", {"world.scene.block_size": [0.05, 0.05, 0.11]}),
               ("blocks 2.5 x 2.5 x 8 cm", {"world.scene.block_size": [0.025, 0.025, 0.08]})],
    "nodes": [("N = 1500", {"babble.nodes": 1500}), ("N = 6000", {"babble.nodes": 6000})],
}
JOINT = {  # a small joint grid over the unknowns that moved the statistics most when alone
    "camera": [{}, CLOSER_CAMERA],
    "table": [{}, {"world.scene.table_xy": [0.75, 0.0], "world.scene.table_top_z": 0.85}],
    "blocks": [{}, {"world.scene.block_size": [0.05, 0.05, 0.15]}],
    "depth range": [{}, {"world.camera.z_near": 0.5}],
}


def default_grid(base: RunConfig | None = None) -> list[SetupSpec]:
    """The hand-picked set-up, each unknown alone, then every combination of the joint grid (less the
    hand-picked one itself)."""
    base = base or study_base()
    specs = [SetupSpec("hand-picked set-up", "none", base)]
    for unknown, values in ONE_AT_A_TIME.items():
        specs += [SetupSpec(name, unknown, with_changes(base, changes)) for name, changes in values]
    for combination in itertools.product(*JOINT.values()):
        changes = {k: v for part in combination for k, v in part.items()}
        varied = [unknown for unknown, part in zip(JOINT, combination) if part]
        if len(varied) >= 2:
            specs.append(SetupSpec("joint: " + ", ".join(varied), "joint", with_changes(base, changes)))
    return specs


def load_grid(path: str | Path) -> list[SetupSpec]:
    """The set-ups of a grid file; a missing file, a bad field or an out-of-range value is one line."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"grid file not found: {path}")
    try:
        grid = yaml_load_typed(schema=SetupGrid, filename=str(path))
    except Exception as e:
        raise ConfigError(f"grid file {path} is not a valid set-up grid: {str(e).splitlines()[0]}") from None
    if not grid.setups:
        raise ConfigError(f"grid file {path} lists no set-ups")
    names = [s.name for s in grid.setups]
    if "" in names or len(set(names)) != len(names):
        raise ConfigError(f"grid file {path}: every set-up needs a name of its own")
    for spec in grid.setups:
        try:
            spec.config.validate()
        except ConfigError as e:
            raise ConfigError(f"grid file {path}, set-up {spec.name!r}: {e}") from None
    return grid.setups


def slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "setup"


def changes_from(config: RunConfig, base: RunConfig) -> dict:
    """The dotted fields in which `config` differs from `base`."""
    def flat(value, prefix=""):
        if dataclasses.is_dataclass(value):
            return {k: v for f in dataclasses.fields(value)
                    for k, v in flat(getattr(value, f.name), f"{prefix}{f.name}.").items()}
        return {prefix[:-1]: value}
    a, b = flat(config), flat(base)
    return {k: a[k] for k in a if a[k] != b.get(k)}


@dataclass(frozen=True)
class SetupJob:
    name: str
    unknown: str
    config_yaml: str
    folder: str
    trajectories: int = EXP2_TRAJECTORIES


def run_setup(job: SetupJob) -> dict:
    """One set-up: babbled into its folder (resumable), measured, and its statistics kept there; statistics of
    another Exp 2 length are measured again on the same graph (`run_study` refuses another config's folder)."""
    from pps_drake.agent.graph import PPSGraph
    from pps_drake.experiments.babble import babble
    folder = Path(job.folder)
    stored, done = folder / "config.yaml", folder / "statistics.json"
    if done.is_file():
        result = json.loads(done.read_text())
        if result["details"]["exp2_trajectories"] == job.trajectories:
            return result
    write_atomic(stored, job.config_yaml)  # first: the graph and statistics beside it are this config's
    config = load_run_config_text(job.config_yaml)
    graph_path = folder / "graph.npz"
    graph = PPSGraph.load(graph_path) if graph_path.is_file() else babble(config, graph_path)
    measured = held_in_statistics(config, graph, trajectories=job.trajectories)
    result = {"name": job.name, "unknown": job.unknown, **measured, "distance": distance(measured["statistics"])}
    write_json(done, result)
    return result


def setup_runner():
    """The pool's runner factory (picklable: a module-level function)."""
    return run_setup


def run_study(specs: list[SetupSpec], out: str | Path, workers: int = 0, progress=None,
              trajectories: int = EXP2_TRAJECTORIES) -> dict:
    """Every set-up's held-in statistics and distance (each in OUT/setups/NAME/, kept for a rerun), with
    `trajectories` of Exp 2 (the paper's 102 by default)."""
    out = Path(out)
    base = study_base()
    slugs = [slug(s.name) for s in specs]
    if len(set(slugs)) != len(slugs):
        raise ConfigError("two set-ups' names give the same folder name; name them apart")
    jobs = [SetupJob(s.name, s.unknown, dump_config(s.config.validate()), str(out / "setups" / k), trajectories)
            for s, k in zip(specs, slugs)]
    for job in jobs:  # before any work: a folder of another set-up of the same name is never reused or overwritten
        stored = Path(job.folder) / "config.yaml"
        if stored.is_file() and stored.read_text() != job.config_yaml:
            raise PpsError(f"{job.folder} holds the work of another set-up named {job.name!r} (its config differs); "
                           "delete the folder or rename the set-up")
    results: dict[str, dict] = {}
    progress = progress or (lambda *a: None)
    progress("identify", 0, len(jobs))

    def done(job: SetupJob, result: dict) -> None:
        results[job.name] = result
        progress("identify", len(results), len(jobs))
    with TrialPool(setup_runner, workers) as pool:
        pool.run(jobs, done)
    setups = []
    for spec in specs:
        result = results[spec.name]
        setups.append({**result, "changes": changes_from(spec.config, base)})
    return {"paper": {k: list(v) for k, v in paper_statistics().items()}, "setups": setups,
            "closest": min(setups, key=lambda s: s["distance"])["name"],
            "closest_with_home_palm_seen": min((s for s in setups if s["details"].get("home_palm_seen")),
                                               key=lambda s: s["distance"], default={"name": None})["name"],
            "nodes_for_paper_density": nodes_for_paper_density(setups)}


def nodes_for_paper_density(setups: list[dict], paper_edges: float = paper.EXPERIMENT_1["heuristic_edges_added"]) -> dict | None:
    """The N at which the hand-picked set-up would have the paper's μ_e edges: edges = a N² fitted (least squares in
    log space) over the hand-picked set-up and its node-count variants."""
    rows = [s for s in setups if s["unknown"] in ("none", "nodes") and not s["changes"].keys() - {"babble.nodes"}]
    if len(rows) < 2:
        return None
    n = np.array([s["details"]["nodes"] for s in rows], float)
    edges = np.array([s["statistics"]["exp1.mu_e_edges"][0] for s in rows], float)
    a = float(np.exp(np.mean(np.log(edges + 0.5) - 2 * np.log(n))))
    return {"nodes": float(np.sqrt(paper_edges / a)), "from_nodes": [int(v) for v in n]}
