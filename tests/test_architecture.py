"""The layout's rules: the firewall that makes results honest, and no import cycles.

The agent's code (pps_drake/agent/) imports nothing of pps_drake outside itself and the core (config,
errors, fileio): never the world, Drake's ground truth, the experimenter, the reports or the analysis.
Of Drake it may use only what a LeafSystem needs to sense and move.
"""
import ast
from pathlib import Path

from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "pps_drake"
CORE = {"pps_drake", "pps_drake.config", "pps_drake.errors", "pps_drake.fileio"}
AGENT_DRAKE = {"pydrake.common.value", "pydrake.systems.framework", "pydrake.systems.sensors"}


def module_files() -> dict[str, Path]:
    """Every module of the installed layout: pps_drake/**, and analysis/ as pps_drake.analysis."""
    files = {}
    for root, prefix in ((PACKAGE, "pps_drake"), (REPO / "analysis", "pps_drake.analysis")):
        for path in root.rglob("*.py"):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            files[".".join([prefix, *parts])] = path
    return files


def imports(path: Path, modules: set[str]) -> set[str]:
    """The modules a file imports, anywhere in it (a function-level import counts too); `from a import b`
    names a.b where b is a module."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names if f"{node.module}.{a.name}" in modules)
    return names


def agent_offences(files: dict[str, Path]) -> dict[str, list[str]]:
    """Per agent module, what it imports that the firewall forbids."""
    offenders = {}
    for module in sorted(m for m in files if m.startswith("pps_drake.agent")):
        bad = {m for m in imports(files[module], set(files))
               if (m.startswith("pps_drake") and m not in CORE and not m.startswith("pps_drake.agent"))
               or (m.startswith("pydrake") and m not in AGENT_DRAKE)
               or m.split(".")[0] == "analysis"}
        if bad:
            offenders[module] = sorted(bad)
    return offenders


def test_the_agent_imports_only_itself_the_core_and_what_a_leaf_system_needs():
    files = module_files()
    assert {"pps_drake.agent.system", "pps_drake.agent.perception", "pps_drake.agent.policies",
            "pps_drake.agent.approach"} <= set(files)
    assert agent_offences(files) == {}


def test_the_firewall_rule_catches_an_agent_module_that_reads_the_truth(tmp_path):
    spy = tmp_path / "spy.py"
    spy.write_text("def peek():\n    from pps_drake.sim.ground_truth import GroundTruth\n    return GroundTruth\n")
    assert agent_offences({"pps_drake.agent.spy": spy}) == {"pps_drake.agent.spy": ["pps_drake.sim.ground_truth"]}


def test_the_core_imports_nothing_else_of_pps_drake():
    files = module_files()
    for module in CORE - {"pps_drake"}:
        assert {m for m in imports(files[module], set(files)) if m.startswith("pps_drake")} <= CORE


def import_cycles(files: dict[str, Path]) -> list[list[str]]:
    """The strongly connected groups of more than one module in the import graph."""
    names = sorted(files)
    index = {m: i for i, m in enumerate(names)}
    edges = [(index[m], index[t]) for m in names for t in imports(files[m], set(files))
             if t in index and t != m and t != "pps_drake"]
    rows, cols = zip(*edges) if edges else ((), ())
    graph = csr_matrix(([1] * len(edges), (rows, cols)), shape=(len(names), len(names)))
    count, labels = connected_components(graph, directed=True, connection="strong")
    groups = [[names[i] for i in range(len(names)) if labels[i] == c] for c in range(count)]
    return [g for g in groups if len(g) > 1]


def test_there_is_no_import_cycle(tmp_path):
    assert import_cycles(module_files()) == []
    (tmp_path / "a.py").write_text("from pps_drake.b import x\n")
    (tmp_path / "b.py").write_text("def f():\n    import pps_drake.a\n")
    assert import_cycles({"pps_drake.a": tmp_path / "a.py", "pps_drake.b": tmp_path / "b.py"}) == [
        ["pps_drake.a", "pps_drake.b"]]


def test_the_world_wires_no_ground_truth_into_the_agent():
    from pps_drake.config import WorldConfig
    from pps_drake.sim.world import build_world
    world = build_world(WorldConfig(mode="dynamic"))
    graph = world.diagram.GetGraphvizString()
    assert "contact_monitor" in graph
    for i in range(world.agent.num_input_ports()):
        port = world.agent.get_input_port(i)
        assert port.get_name() in {"proprioception", "color_image", "depth_image", "palmar_signal"}
