"""A graph belongs to the world it was babbled in: its stored percepts are the camera's, the scene's and
the perception settings' of that world. Every consumer of a graph checks that its own world is the same."""
from __future__ import annotations

from pps_drake.agent.graph import PPSGraph
from pps_drake.config import RunConfig, load_run_config_text, world_differences
from pps_drake.errors import ConfigError


def graph_config(graph: PPSGraph) -> RunConfig | None:
    """The RunConfig the graph was babbled with (from its metadata), if it carries one."""
    text = graph.meta.get("config")
    return load_run_config_text(text) if text else None


def require_graph_world(graph: PPSGraph, config: RunConfig, allow_mismatch: bool = False, name: str = "the graph") -> list[str]:
    """The percept-shaping settings in which `config` differs from the graph's own world; a one-line
    ConfigError naming them, unless the user allows the mismatch (then they are returned, to be recorded)."""
    built = graph_config(graph)
    if built is None:
        return []
    differ = world_differences(built, config)
    if differ and not allow_mismatch:
        shown = ", ".join(differ[:6]) + (f" and {len(differ) - 6} more" if len(differ) > 6 else "")
        raise ConfigError(f"{name} was babbled in another world ({shown} differ from this config): babble a graph "
                          "with this config, or pass --allow-world-mismatch if you mean it")
    return differ
