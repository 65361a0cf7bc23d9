"""Shared, session-wide fixtures: worlds and ground truth are built once (each takes ~0.5 s).

The tests of the mechanics (physics, perception, trials, learning) run in the hand-picked set-up
(`HANDPICKED_CAMERA`, the profile `handpicked`), whose camera sees the hand at home, where the defaults'
camera (the set-up `pps-drake identify` chose) does not; they test the machinery, not the set-up. The
defaults run end to end in the quick profile's tests (test_pipeline.py, test_cli.py, test_faults.py).
"""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from pps_drake.config import ReflexSettings, RunConfig, SceneSettings, WorldConfig
from pps_drake.experiments.identify_study import study_base
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.world import build_world

REPO = Path(__file__).resolve().parents[1]
# A copy of shared/baxter/baxter_facts.json (public numbers), so that a fresh clone tests everything.
FACTS = REPO / "tests" / "data" / "baxter_facts.json"
HANDPICKED_CAMERA = study_base().world.camera


def handpicked(config: WorldConfig | RunConfig | None = None, **changes):
    """A WorldConfig (default) or RunConfig in the hand-picked set-up, with `changes` to its world."""
    config = config or WorldConfig()
    if isinstance(config, RunConfig):
        return dataclasses.replace(config, world=handpicked(config.world, **changes))
    return dataclasses.replace(config, camera=HANDPICKED_CAMERA, **changes)


@pytest.fixture(scope="session")
def facts():
    return json.loads(FACTS.read_text())


@pytest.fixture(scope="session")
def truth():
    return GroundTruth(handpicked())


@pytest.fixture(scope="session")
def kinematic_world():
    return build_world(handpicked(mode="kinematic"))


@pytest.fixture(scope="session")
def dynamic_config():
    return handpicked(mode="dynamic", scene=SceneSettings(blocks=["red"]), reflex=ReflexSettings(enabled=True))


def random_valid_configurations(truth, n, seed, start=None, margin_px=2.0):
    """A babbling-like random walk (eq. 9 steps) kept to within limits, collision free, palm in view."""
    rng = np.random.default_rng(seed)
    lower, upper = truth.joint_limits()
    q = np.asarray(truth.config.home_q if start is None else start, float)
    out = []
    while len(out) < n:
        candidate = q + rng.normal(0.0, 0.1 * (upper - lower))
        if not truth.within_limits(candidate) or not truth.config_collision_free(candidate):
            continue
        if not truth.in_view(truth.palm_uv_depth(candidate), margin_px)[0]:
            continue
        q = candidate
        out.append(q)
    return np.array(out)


@pytest.fixture(scope="session")
def small_graph(tmp_path_factory):
    """A 120-node PPS graph babbled once for the session (a few seconds)."""
    from pps_drake.config import BabbleSettings
    from pps_drake.experiments.babble import babble
    path = tmp_path_factory.mktemp("graph") / "graph.npz"
    config = handpicked(RunConfig(seed=7, babble=BabbleSettings(nodes=120, checkpoint_every=50)))
    return babble(config, path), path, config
