"""The grasp mechanics in the dynamic world with the reflex on, classified from the agent's own senses.

Ground truth sets the scenes up (where the block stands, which configurations approach it); the agent
in the trial sees only its percepts and proprioception, and its outcome is compared with Drake's.
"""
import dataclasses

import numpy as np
import pytest

from pps_drake.agent.grasp import preshape_configuration
from pps_drake.agent.policies import Plan, replay_plan
from pps_drake.experiments.grasp_experiments import score
from pps_drake.experiments.trial_world import TrialWorld
from pps_drake.sim.models import block_pose_on_table
from pps_drake.sim.scene_ik import palm_inverse_kinematics
from pps_drake.sim.world import follow_path

X, Y = 0.72, 0.12  # a spot on the table the arm reaches with the gripper pointing down


@pytest.fixture(scope="module")
def runner(small_graph):
    graph, _, config = small_graph
    return TrialWorld(config, graph, ["red"], reflex=True)


def top_down_approach(runner, graph, config) -> Plan:
    """From home's neighbour to 10 cm above the block, then straight down along the gripper vector until
    the block stands between the pads, the pads parallel to two of its faces (a block met at a slant
    can be squeezed out and tip over: a Palmar bump, the subject of Exp. 12)."""
    truth, top = runner.truth, config.world.scene.table_top_z
    q_down = palm_inverse_kinematics(truth, [X, Y, top + 0.075], graph.q[graph.home], finger_axis=[0, 1, 0])
    q_above = palm_inverse_kinematics(truth, [X, Y, top + 0.175], q_down, finger_axis=[0, 1, 0])
    assert q_down is not None and q_above is not None
    neighbour = int(graph.neighbors(graph.home)[0])
    return Plan(path=[graph.home, neighbour], n_f=neighbour, extra=[q_above, q_down], q_f_star=q_down,
                info={"policy": "test: top-down approach"})


def outcome(runner, record) -> dict:
    return score(record, boundary=0.8, drop_percent=20.0, color="red")


def test_an_approach_along_the_gripper_vector_triggers_the_reflex_and_grasps(small_graph, runner):
    graph, _, config = small_graph
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    record = runner.trial(poses, lambda objects: top_down_approach(runner, graph, config)).to_dict()
    result = outcome(runner, record)
    assert result["activated"] and result["activated_truth"]
    assert 20.0 < record["apertures"][-1] < 80.0  # closed onto the 3.5 cm block, not on nothing
    assert record["return_nodes"] == [int(graph.neighbors(graph.home)[0]), graph.home]
    assert all(record["return_held_truth"])  # Drake: both pads hold it all the way home
    assert result["agent"] == "grasp" and result["truth"] == "grasp"


def test_a_closed_hand_goes_home_by_its_carry_route_not_the_way_it_came(small_graph, runner):
    graph, _, config = small_graph
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    plan = top_down_approach(runner, graph, config)
    came_by = plan.path[1]
    other = next(int(n) for n in graph.neighbors(graph.home) if int(n) != came_by)
    plan = dataclasses.replace(plan, stop_at_reflex=20.0, watch_until=2, carry=[plan.extra[0]],
                               carry_path=[other, graph.home])  # lifted 10 cm, then home by another node
    record = runner.trial(poses, lambda objects: plan).to_dict()
    assert record["stop_index"] == 3  # the hand closed at the block
    assert record["return_nodes"] == [other, graph.home] and record["carry_path"] == [other, graph.home]
    assert all(record["return_held_truth"]) and outcome(runner, record)["truth"] == "grasp"


def test_a_closed_hand_carries_its_block_home_each_joint_at_its_own_speed(small_graph, runner):
    graph, _, config = small_graph
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    plan = top_down_approach(runner, graph, config)
    plan = dataclasses.replace(plan, stop_at_reflex=20.0, watch_until=2, carry=[plan.extra[0]],
                               carry_path=[int(plan.path[1]), graph.home])
    way_home_s = {}
    for speeds in (None, (1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0)):
        carried = dataclasses.replace(plan, carry_joint_speeds=speeds)
        record = runner.trial(poses, lambda objects, carried=carried: carried).to_dict()
        way_home_s[speeds] = sum(m.simulated_s for m in runner.move_times if m.part == "way home")
        assert all(record["return_held_truth"]) and outcome(runner, record)["agent"] == "grasp"
        assert record.get("carry_joint_speeds") == (None if speeds is None else list(speeds))
        assert replay_plan(record).carry_joint_speeds == speeds
    assert way_home_s[(1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0)] < way_home_s[None]


def test_a_closed_hand_holds_still_at_home_before_its_last_look(small_graph, runner):
    graph, _, config = small_graph
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    plan = dataclasses.replace(top_down_approach(runner, graph, config), stop_at_reflex=20.0, watch_until=2)
    at_once = runner.trial(poses, lambda objects: plan).to_dict()
    held = runner.trial(poses, lambda objects: dataclasses.replace(plan, hold_at_home_s=0.5)).to_dict()
    # each move's part, in the trial's order, and the simulated time all of them took
    parts = [m.part for m in runner.move_times]
    assert parts == sorted(parts, key=["home", "way in", "way home", "hold"].index) and parts[0] == "home"
    assert parts.count("way in") == held["stop_index"] and parts.count("way home") >= len(held["return_nodes"])
    assert [m.simulated_s for m in runner.move_times if m.part == "hold"][0] == 0.5 and parts.count("hold") == 2
    assert len(held["apertures"]) == len(parts) - 1  # every move's percept but the hold's wait
    assert sum(m.simulated_s for m in runner.move_times) == pytest.approx(held["sim_time"])
    assert "hold_at_home_s" not in at_once and held["hold_at_home_s"] == 0.5
    assert replay_plan(held).hold_at_home_s == 0.5
    assert len(held["apertures"]) == len(at_once["apertures"]) + 1  # home looked at again, after the hold
    assert held["sim_time"] >= at_once["sim_time"] + 0.5
    assert held["return_nodes"] == at_once["return_nodes"] and held["return_held_truth"][-1]
    assert outcome(runner, held)["agent"] == outcome(runner, held)["truth"] == "grasp"


def test_a_side_swipe_bumps_the_block_without_a_reflex(small_graph, runner):
    graph, _, config = small_graph
    truth, top = runner.truth, config.world.scene.table_top_z
    swipe, q = [], graph.q[graph.home]
    for y in np.linspace(Y + 0.15, Y - 0.15, 7):  # the leading finger meets the block side on
        q = palm_inverse_kinematics(truth, [X, y, top + 0.055], q, finger_axis=[0, 1, 0])
        assert q is not None
        swipe.append(q)
    neighbour = int(graph.neighbors(graph.home)[0])
    above = palm_inverse_kinematics(truth, [X, Y + 0.15, top + 0.2], swipe[0])
    plan = Plan(path=[graph.home, neighbour], n_f=neighbour, extra=[above, *swipe], info={"policy": "test: swipe"})
    record = runner.trial({"red": block_pose_on_table(config.world.scene, X, Y)}, lambda objects: plan).to_dict()
    result = outcome(runner, record)
    assert not result["activated"] and not result["activated_truth"]
    assert record["ground_truth"]["red"]["moved"]
    assert result["agent"] == "bump" and result["truth"] == "bump"


def test_closed_fingers_never_trigger_the_reflex(small_graph, runner):
    graph, _, config = small_graph
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    record = runner.trial(poses, lambda objects: top_down_approach(runner, graph, config), aperture=0.0).to_dict()
    result = outcome(runner, record)
    assert not result["activated"] and not result["activated_truth"]
    assert result["agent"] in ("bump", "miss") and result["agent"] == result["truth"]


def test_eq_15_places_the_preshape_point_where_intended(small_graph, runner):
    graph, _, config = small_graph
    truth, top = runner.truth, config.world.scene.table_top_z
    q_final = palm_inverse_kinematics(truth, [X, Y, top + 0.075], graph.q[graph.home])
    scale = runner.scale
    jacobian = (truth.image_jacobian(q_final) * np.array([[1.0], [1.0], [scale]])).T  # 7x3, as the agent fits it
    g = np.array([1.0, -2.0])
    q_pre = preshape_configuration(q_final, g, 15.0, jacobian)
    moved = truth.palm_uv_depth(q_pre) - truth.palm_uv_depth(q_final)
    assert np.allclose(moved[:2], -15.0 * g / np.linalg.norm(g), atol=1.5), moved
    assert abs(moved[2] * scale) < 2.0  # depth unchanged, to the same linearisation error as u and v


def test_without_the_reflex_the_same_approach_passes_around_the_block(small_graph):
    graph, _, config = small_graph
    runner = TrialWorld(dataclasses.replace(config), graph, ["red"], reflex=False)
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    record = runner.trial(poses, lambda objects: top_down_approach(runner, graph, config)).to_dict()
    result = outcome(runner, record)
    assert not result["activated"] and not result["activated_truth"]
    assert not record["ground_truth"]["red"]["moved"]  # the open fingers came down on either side of it
    assert result["agent"] == "miss" and result["truth"] == "miss"


def test_a_hand_closed_on_the_block_ends_its_move_there_with_closed_drop(small_graph, runner):
    """Exp 13's final motion aims past the block's centre: the closed hand holding the block cannot get
    there. With `closed_drop` the move ends once the hand has closed and is still, holding the block;
    without it the agent waits for its settle timeout."""
    graph, _, config = small_graph
    world, simulator, context = runner.world, runner.simulator, runner.context
    top = config.world.scene.table_top_z
    plan = top_down_approach(runner, graph, config)
    q_deep = palm_inverse_kinematics(runner.truth, [X, Y, top + 0.045], plan.extra[1], finger_axis=[0, 1, 0])
    assert q_deep is not None
    poses = {"red": block_pose_on_table(config.world.scene, X, Y)}
    took, held = {}, {}
    for drop in (None, 20.0):
        world.reset(context, graph.q[graph.home], 100.0, poses)
        context.SetTime(0.0)
        simulator.Initialize()
        for q in (graph.q[plan.path[1]], plan.extra[0]):
            assert follow_path(world, simulator, np.r_[q, 100.0][None])
        start = context.get_time()
        assert follow_path(world, simulator, np.r_[q_deep, 100.0][None], closed_drop=drop)
        took[drop] = context.get_time() - start
        held[drop] = runner._held_truth("red")  # Drake: both pads on the block
    assert took[None] >= config.world.agent.settle_timeout  # blocked: only the timeout ends the move
    assert took[20.0] < took[None] - 1.0, took
    assert held[None] and held[20.0], (took, held)
