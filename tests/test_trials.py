"""The reach trial runner in the dynamic world (Exps. 2-7's mechanics), on a small graph.

Ground truth sets the scenes up here (where to put a block, which configuration reaches it); the agent in
the trial sees only its percepts.
"""
import numpy as np
import pytest

from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.sim.models import block_pose_on_table
from pps_drake.sim.scene_ik import palm_inverse_kinematics


@pytest.fixture(scope="module")
def runner(small_graph):
    graph, _, config = small_graph
    return TrialWorld(config, graph, ["red"])


def test_a_short_trajectory_away_from_the_block_leaves_it_unchanged(small_graph, runner):
    graph, _, _ = small_graph
    poses = runner.place_blocks(np.random.default_rng(5))
    neighbour = int(graph.neighbors(graph.home)[0])
    record = runner.trial(poses, lambda objects: (neighbour, None, {"policy": "test"})).to_dict()
    assert record["path"][0] == graph.home and record["path"][-1] == neighbour
    assert len(record["objects"]) == 1  # the agent found the one block by its novel colour
    truth = record["ground_truth"]["red"]
    assert not truth["robot_contact"] and not truth["moved"]
    assert record["ious"][0] > 0.95


def test_a_hand_that_lands_on_the_block_bumps_it_and_its_iou_drops(small_graph, runner):
    graph, _, config = small_graph
    top = config.world.scene.table_top_z
    x, y = 0.75, 0.2
    q_final = palm_inverse_kinematics(runner.truth, [x, y - 0.03, top + 0.08], graph.q[graph.home], finger_axis=[0, 1, 0])
    assert q_final is not None  # a finger (3 cm along y from the palm) comes down on the block's top
    poses = {"red": block_pose_on_table(config.world.scene, x, y)}
    neighbour = int(graph.neighbors(graph.home)[0])
    record = runner.trial(poses, lambda objects: (neighbour, q_final, {"policy": "test"})).to_dict()
    truth = record["ground_truth"]["red"]
    assert truth["robot_contact"] and truth["moved"]
    assert record["ious"][0] < 0.6
    assert record["change_seen_at"] is not None


def test_an_occlusion_is_seen_but_not_counted_as_a_bump(small_graph, runner):
    graph, _, config = small_graph
    truth, top = runner.truth, config.world.scene.table_top_z
    camera = truth.X_WC.translation()
    distances, _ = graph.shortest_paths_from(graph.home)
    found = None
    for i in np.argsort(distances):  # the nearest node whose hand hangs high in front of a spot on the table
        hand = truth.frame_point(graph.q[i], "left_gripper_base")  # solid: the palm itself is a gap
        if not np.isfinite(graph.palm_center[i]).all() or hand[2] < top + 0.3:
            continue
        ray = hand - camera
        spot = camera + ray * (top + 0.05 - camera[2]) / ray[2]
        if 0.5 < spot[0] < 1.25 and -0.38 < spot[1] < 0.38:
            found = int(i), spot
            break
    assert found is not None
    node, spot = found
    poses = {"red": block_pose_on_table(config.world.scene, spot[0], spot[1])}
    record = runner.trial(poses, lambda objects: (node, None, {"policy": "test"})).to_dict()
    assert record["change_seen_at"] is not None  # the hand hid the block from view at some node
    assert not record["ground_truth"]["red"]["robot_contact"]
    assert record["ious"][0] > 0.9  # home does not confirm it: not a bump
