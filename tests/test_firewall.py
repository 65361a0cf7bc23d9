"""The firewall that makes results honest: what the agent learns from never reads ground truth."""
import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "pps_drake"
# Modules that set up or score experiments may ask Drake for the truth; nothing else may.
# babble: the rejection sampler is the paper's "manufacturer-provided" safety model, used for nothing else;
# figures: the ground-truth figures (labelled so); trials: the experimenter, who places blocks, runs the
# world and scores with ground truth (the agent's choices in it come from reach.py); probe: the agent's
# small moves, made in the kinematic world, which it senses through colour and depth images only.
# replay: the viewer, which draws the graph's true palm points.
ALLOWED = {"ground_truth", "world", "placement", "snapshot", "cli", "pipeline", "babble", "figures", "trials",
           "probe", "replay"}


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def test_agent_side_modules_never_import_ground_truth_or_analysis():
    offenders = {}
    for path in PACKAGE.glob("*.py"):
        if path.stem in ALLOWED:
            continue
        bad = {m for m in imported_modules(path)
               if m.startswith("analysis") or "ground_truth" in m or m.endswith(".world")}
        if bad:
            offenders[path.name] = sorted(bad)
    assert not offenders


def test_the_world_wires_no_ground_truth_into_the_agent():
    from pps_drake.config import WorldConfig
    from pps_drake.world import build_world
    world = build_world(WorldConfig(mode="dynamic"))
    graph = world.diagram.GetGraphvizString()
    assert "contact_monitor" in graph
    for i in range(world.agent.num_input_ports()):
        port = world.agent.get_input_port(i)
        assert port.get_name() in {"proprioception", "color_image", "depth_image", "palmar_signal"}
