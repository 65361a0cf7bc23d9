"""What the Exp 13 evidence scripts read from a `reproduce` folder: its config, its graph and its exp13.json."""
import json
from pathlib import Path

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig, load_run_config
from pps_drake.logs import quiet_drake


def load_exp13_run(folder: Path) -> tuple[RunConfig, PPSGraph, dict]:
    """(config, graph, the `exp13` part of exp13/exp13.json) of a finished run folder; Drake's log quieted."""
    quiet_drake()
    config = load_run_config(folder / "config.yaml")
    graph = PPSGraph.load(folder / "graph.npz")
    return config, graph, json.loads((folder / "exp13" / "exp13.json").read_text())["exp13"]
