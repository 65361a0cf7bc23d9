"""The reach trial runner in the dynamic world (Exps. 2-7's mechanics), on a small graph."""
import numpy as np

from pps_drake.trials import ReachWorld


def test_a_short_trajectory_away_from_the_block_leaves_it_unchanged(small_graph):
    graph, _, config = small_graph
    runner = ReachWorld(config, graph, ["red"])
    poses = runner.place_blocks(np.random.default_rng(5))
    neighbour = int(graph.neighbors(graph.home)[0])
    record = runner.trial(poses, lambda objects: (neighbour, None, {"policy": "test"}))
    assert record["path"][0] == graph.home and record["path"][-1] == neighbour
    assert len(record["objects"]) == 1  # the agent found the one block by its novel colour
    truth = record["ground_truth"]["red"]
    if not truth["robot_contact"]:
        assert not truth["moved"]
        assert record["ious"][0] > 0.85  # small in the image (about 4 x 8 px): IOU is noisy at its edges
    assert set(record) >= {"placement", "n_f", "executed_path", "change_seen_at", "occlusion_reruns", "ious"}
