"""What the Exp 13 evidence scripts read from a `reproduce` folder (its config, its graph and its exp13.json),
and the block's own axes they measure the hand against."""
import json
from pathlib import Path

import numpy as np

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig, load_run_config
from pps_drake.logs import quiet_drake


def exp13_part(folder: Path) -> dict:
    """The `exp13` part of a run folder's exp13/exp13.json; a one-line exit if its Exp 13 stage never ran."""
    path = folder / "exp13" / "exp13.json"
    if not path.is_file():
        raise SystemExit(f"{folder}: no exp13/exp13.json (run its Exp 13 stage first)")
    return json.loads(path.read_text())["exp13"]


def load_exp13_run(folder: Path) -> tuple[RunConfig, PPSGraph, dict]:
    """(config, graph, `exp13_part`) of a finished run folder; Drake's log quieted."""
    part = exp13_part(folder)
    quiet_drake()
    config = load_run_config(folder / "config.yaml")
    graph = PPSGraph.load(folder / "graph.npz")
    return config, graph, part


def block_axes(block) -> tuple[np.ndarray, np.ndarray]:
    """A block's long axis and the level line across it (world unit vectors; across is zero-safe for a
    standing block, where it is undefined)."""
    length = block.rotation().matrix()[:, 2]
    across = np.cross([0.0, 0.0, 1.0], length)
    return length, across / max(np.linalg.norm(across), 1e-9)


def degrees(cosine: float) -> float:
    """The angle (degrees) whose cosine is given, clipped into arccos's domain."""
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
