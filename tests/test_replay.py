"""replay: a saved trial run again in Meshcat, saved as standalone HTML, opened in headless Chromium."""
import json
import os
import shutil
import signal
import subprocess

import numpy as np
import pytest

from pps_drake.cli import main
from pps_drake.config import dump_config
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.trial_world import TrialWorld

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(html, png, profile_dir, attempts=3, timeout_s=60) -> np.ndarray:
    """Headless Chromium with software WebGL (no GPU here), flags as this machine needs them.

    Chromium's `--virtual-time-budget` now and then never expires, or the browser writes the file and does not
    exit (known upstream hangs; one stopped CI for 120 s). So a hung browser and its children are killed, a file it
    wrote counts, and otherwise it is tried again with a fresh profile.
    """
    import cv2
    errors = []
    for attempt in range(attempts):
        png.unlink(missing_ok=True)
        log = png.with_suffix(f".{attempt}.log")
        with log.open("wb") as out:
            browser = subprocess.Popen(
                [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 f"--user-data-dir={profile_dir}-{attempt}", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
                 "--window-size=800,600", "--virtual-time-budget=8000", f"--screenshot={png}", f"file://{html}"],
                stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
            try:
                status = f"exit code {browser.wait(timeout=timeout_s)}"
            except subprocess.TimeoutExpired:
                os.killpg(browser.pid, signal.SIGKILL)
                browser.wait()
                status = f"hung for {timeout_s} s"
        image = cv2.imread(str(png)) if png.exists() else None
        if image is not None:
            return image.astype(float)
        errors.append(f"try {attempt + 1}: {status}, no screenshot; last output: {log.read_text(errors='replace')[-300:]!r}")
    pytest.fail(f"headless Chromium never wrote a screenshot of {html.name}:\n" + "\n".join(errors))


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
