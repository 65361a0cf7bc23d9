"""Speed work must not change the physics it keeps: trials against golden records of the code before it.

`tests/data/golden_trials.json` holds six trials' records (three placements, reflex off and on; bumps
and a clear miss) on the suite's small graph. Commit 0fb9f21 made them, before the speed work; they were
made again, with the fields they had, when the table top became compliant hydroelastic (the physics
changed on purpose: blocks had rested on one point-contact corner). The outcomes they record (contact,
moved) did not change then; the block's exact poses, apertures and IOUs did. With every
move simulated (`control.free_motion: dynamic`) today's code must give them back exactly. With free
moves made kinematically (`free_motion: kinematic`), the ground truth's contact and movement must stay
the same.
"""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from pps_drake.experiments.pool import TrialPool
from pps_drake.experiments.trial_world import TrialWorld

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden_trials.json").read_text())


class GoldenTrials:
    """A runner factory for `TrialPool` and its runner at once: a job is a reflex setting, whose three
    trials run in turn in one world, as the golden records were made."""

    def __init__(self, graph, config, free_motion: str):
        control = dataclasses.replace(config.world.control, free_motion=free_motion)
        self.graph, self.config = graph, dataclasses.replace(config, world=dataclasses.replace(config.world, control=control))

    def __call__(self, reflex: bool | None = None):
        if reflex is None:
            return self
        graph, out = self.graph, {}
        world = TrialWorld(self.config, graph, ["red"], reflex=reflex)
        for i in range(3):
            rng = np.random.default_rng([7, 55, i])
            poses = world.place_blocks(rng)
            seen = np.isfinite(graph.hand_center).all(axis=1)
            target = world.truth.project(poses["red"].translation()[None])[0][:2]
            n_f = (int(np.flatnonzero(seen)[np.argmin(np.linalg.norm(graph.hand_center[seen, :2] - target, axis=1))])
                   if i else int(rng.integers(graph.n_nodes)))
            record = world.trial(poses, lambda objects, n_f=n_f: (n_f, None, {"policy": "golden"}))
            out[f"reflex={reflex}/{i}"] = record.to_dict()
        return out


def golden_trials(graph, config, free_motion: str) -> dict:
    """The six trials, each reflex setting on its own core."""
    out = {}
    with TrialPool(GoldenTrials(graph, config, free_motion), 2) as pool:
        pool.run([False, True], lambda reflex, records: out.update(records))
    return json.loads(json.dumps(out, sort_keys=True, default=lambda v: np.asarray(v).tolist()))


@pytest.fixture(scope="module")
def graph_and_config(small_graph):
    graph, _, config = small_graph
    assert config.seed == 7 and graph.n_nodes == 120  # the graph the golden records were made on
    return graph, config


# Record fields added since the golden records were made (Exp 13's); the physics they record is not older.
ADDED_SINCE = {"block_poses_after", "stop_at_reflex", "watch_until", "past_own_hand"}
OBJECT_KEYS_ADDED_SINCE = {"body_pixels", "body_center"}  # each object's silhouette (Exp 13)


def as_golden(record: dict, golden: dict) -> dict:
    """The record's fields that the golden one has, its objects without the keys added since."""
    kept = {f: record[f] for f in golden if f in record}
    if "objects" in kept:
        kept["objects"] = [{k: v for k, v in o.items() if k not in OBJECT_KEYS_ADDED_SINCE} for o in kept["objects"]]
    return kept


def test_every_move_simulated_gives_the_golden_records_exactly(graph_and_config):
    now = golden_trials(*graph_and_config, "dynamic")
    assert all(set(o) >= OBJECT_KEYS_ADDED_SINCE for record in now.values() for o in record["objects"])
    assert {key: as_golden(record, GOLDEN[key]) for key, record in now.items()} == GOLDEN
    assert all(set(record) - set(GOLDEN[key]) <= ADDED_SINCE for key, record in now.items())


def test_free_moves_made_kinematically_keep_the_outcomes(graph_and_config):
    fast = golden_trials(*graph_and_config, "kinematic")
    assert set(fast) == set(GOLDEN)
    for key, old in GOLDEN.items():
        new = fast[key]
        assert new["ground_truth"]["red"]["robot_contact"] == old["ground_truth"]["red"]["robot_contact"], key
        assert new["ground_truth"]["red"]["moved"] == old["ground_truth"]["red"]["moved"], key
        assert new["reflex_active_truth"] == old["reflex_active_truth"], key
        assert new["path"] == old["path"], key
    # How far a knocked block goes is chaotic: the agent's IOUs may differ where the block was hit (here one
    # block ends out of view instead of pushed aside); the paper profile's comparison is in README.
