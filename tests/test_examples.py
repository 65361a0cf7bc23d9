"""The examples/ scripts run as a user would run them (small sizes), and say what they claim."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run_example(name: str, *args: str) -> str:
    result = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def example_graph(tmp_path_factory):
    out = tmp_path_factory.mktemp("examples") / "graph.npz"
    text = run_example("babble_small_graph.py", "--nodes", "80", "--seed", "3", "--out", str(out))
    assert re.search(r"^80 nodes, \d+ edges", text, re.M) and out.is_file()
    return out


def test_the_learned_jacobian_is_compared_with_drakes(example_graph):
    text = run_example("jacobian_at_a_node.py", "--graph", str(example_graph))
    error = float(re.search(r"relative Frobenius error ([\d.]+)", text).group(1))
    assert 0.0 < error < 10.0 and "Drake's true image Jacobian" in text


def test_a_reach_trial_runs_and_renders(example_graph, tmp_path):
    image = tmp_path / "reach.png"
    text = run_example("reach_trial.py", "--graph", str(example_graph), "--out", str(image))
    assert "ground truth: contact" in text and image.read_bytes()[:4] == b"\x89PNG"
