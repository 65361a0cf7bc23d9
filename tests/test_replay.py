"""replay: a saved trial run again in Meshcat, saved as standalone HTML, opened in headless Chromium."""
import json
import shutil
import subprocess

import numpy as np
import pytest

from pps_drake.cli import main
from pps_drake.config import dump_config
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.trial_world import TrialWorld

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, profile_dir) -> np.ndarray:
    """Headless Chromium with software WebGL (no GPU here), flags as this machine needs them."""
    import cv2
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    f"--user-data-dir={profile_dir}", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                    "--window-size=800,600", "--virtual-time-budget=8000", f"--screenshot={png}",
                    f"file://{html}"], check=True, capture_output=True, timeout=120)
    return cv2.imread(str(png)).astype(float)


@pytest.fixture(scope="module")
def saved_run(small_graph, tmp_path_factory):
    """A folder laid out as `reproduce` writes it, holding one real trial with the reflex on."""
    graph, graph_path, config = small_graph
    run = tmp_path_factory.mktemp("run")
    shutil.copy(graph_path, run / "graph.npz")
    (run / "grasp").mkdir()
    (run / "grasp" / "config.yaml").write_text(dump_config(config))
    world = TrialWorld(config, graph, ["red"], reflex=True)
    poses = world.place_blocks(np.random.default_rng([config.seed, 1, 0]))
    n_f = int(graph.neighbors(graph.home)[0])
    record = world.trial(poses, lambda objects: (n_f, None, {"policy": "test"})).to_dict()
    record.update(placement_index=0, target="red", key="exp11/0")
    record["grasp"] = score(record, 0.8, config.grasp.reflex_drop_percent, "red")
    (run / "grasp" / "grasp.json").write_text(json.dumps({"exp11": {"records": [record]}, "learned_boundary": 0.8},
                                                         default=lambda v: v.tolist()))
    return run, record


def test_replay_runs_the_trial_again_and_saves_an_offline_page(saved_run, tmp_path, capsys):
    run, record = saved_run
    html = tmp_path / "trial.html"
    assert main(["replay", str(run), "--trial", "exp11/0", "--html", str(html), "--nodes"]) == 0
    seen = json.loads(capsys.readouterr().out.splitlines()[0])
    assert seen["outcome"] == seen["saved_outcome"] == record["grasp"]["agent"]  # deterministic
    assert np.allclose(seen["ious"], record["ious"])
    text = html.read_text()
    assert "<script src=" not in text and "animation" in text  # its JavaScript and recording are inside
    assert main(["replay", str(run), "--trial", "exp11/5", "--html", str(html)]) == 2
    assert "no trial 5" in capsys.readouterr().err


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)")
def test_the_replay_page_renders_the_scene_in_headless_chromium(saved_run, tmp_path):
    from pydrake.geometry import Meshcat
    run, _ = saved_run
    html, empty = tmp_path / "trial.html", tmp_path / "empty.html"
    assert main(["replay", str(run), "--trial", "exp11/0", "--html", str(html)]) == 0
    empty.write_text(Meshcat().StaticHtml())
    scene = screenshot(html, tmp_path / "scene.png", tmp_path / "profile-a")
    blank = screenshot(empty, tmp_path / "empty.png", tmp_path / "profile-b")
    assert scene.shape == blank.shape == (600, 800, 3)
    changed = np.abs(scene - blank).max(axis=2) > 30
    assert changed.mean() > 0.02, f"only {changed.mean():.1%} of the page differs from an empty Meshcat"
