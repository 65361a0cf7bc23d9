"""The kinematic world: its named ports, the agent's path following and percepts, and the camera's truth."""
import numpy as np
import pytest
from conftest import handpicked, random_valid_configurations
from pydrake.systems.analysis import Simulator

from pps_drake.config import SceneSettings, WorldConfig
from pps_drake.experiments.placement import sample_unoccluded_placements, visible_fractions
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.labels import visual_label
from pps_drake.sim.scene_ik import palm_inverse_kinematics
from pps_drake.sim.world import build_world, follow_path

AGENT_INPUTS = ["proprioception", "color_image", "depth_image", "palmar_signal"]
WORLD_OUTPUTS = ["commanded_configuration", "proprioception", "color_image", "depth_image", "label_image",
                 "palmar_signal", "reflex_active"]


@pytest.mark.parametrize("mode", ["kinematic", "dynamic"])
def test_both_modes_expose_the_same_named_ports(mode):
    world = build_world(WorldConfig(mode=mode))
    assert [world.agent.get_input_port(i).get_name() for i in range(world.agent.num_input_ports())] == AGENT_INPUTS
    assert world.agent.get_output_port(0).get_name() == "commanded_configuration"
    assert [world.diagram.get_output_port(i).get_name()
            for i in range(world.diagram.num_output_ports())] == WORLD_OUTPUTS
    context = world.create_context()
    assert np.allclose(world.port("proprioception").Eval(context), world.config.home_q + [100.0], atol=1e-9)
    color = world.port("color_image").Eval(context)
    depth = world.port("depth_image").Eval(context)
    assert (color.width(), color.height(), depth.width(), depth.height()) == (160, 120, 160, 120)


def test_the_dynamic_worlds_camera_sees_what_the_kinematic_worlds_sees(truth):
    """The dynamic world renders a copy of its scene, posed from the simulated plant: the same pixels,
    depths and labels as the kinematic world, whose one SceneGraph renders; the simulated one has no renderer."""
    scene = SceneSettings(blocks=["red", "green"], palm_marker=False)
    worlds = [build_world(handpicked(mode=mode, scene=scene)) for mode in ("kinematic", "dynamic")]
    assert worlds[1].scene_graph.RendererCount() == 0
    q = random_valid_configurations(truth, 3, seed=11)[-1]
    blocks = sample_unoccluded_placements(worlds[0], truth, np.random.default_rng(4))
    images = []
    for world in worlds:
        context = world.create_context(q=q, block_poses=blocks)
        images.append([np.array(world.port(name).Eval(context).data)
                       for name in ("color_image", "depth_image", "label_image")])
    for kinematic, dynamic in zip(*images):
        assert np.array_equal(kinematic, dynamic)
    assert (images[1][2] == visual_label(worlds[1], worlds[1].plant.GetBodyByName("l_gripper_l_finger_tip"))).any()


def test_kinematic_agent_is_placed_at_each_node_and_perceives_only_marked_nodes(kinematic_world, truth):
    percepts = []
    world = build_world(WorldConfig(mode="kinematic"), on_percept=percepts.append)
    nodes = random_valid_configurations(truth, 5, seed=3)
    waypoints = np.column_stack([nodes, np.full(len(nodes), 100.0)])
    observe = np.array([True, False, True, True, False])
    simulator = Simulator(world.diagram, world.create_context())
    simulator.Initialize()
    assert follow_path(world, simulator, waypoints, observe)
    assert [p.node for p in percepts] == [0, 2, 3]
    for p in percepts:
        assert np.allclose(p.q, waypoints[p.node]) and p.settled
        assert p.rgb.shape == (120, 160, 3) and p.rgb.dtype == np.uint8
        assert p.depth.shape == (120, 160) and p.depth.dtype == np.float32
    assert np.allclose(world.robot_positions(simulator.get_context())[:7], nodes[-1])


def test_projected_palm_point_lies_at_the_palm_markers_centroid(kinematic_world, truth):
    """Median under 1.5 px over 50 random valid configurations where the marker is seen at all."""
    world = kinematic_world
    marker = world.plant.GetBodyByName("palm_marker", world.models.marker)
    label = visual_label(world, marker)
    errors = []
    context = world.create_context()
    for q in random_valid_configurations(truth, 400, seed=11):
        world.place(context, q)
        mask = world.port("label_image").Eval(context).data[:, :, 0] == label
        if mask.sum() < 4:  # hidden behind the arm: no centroid to compare
            continue
        rows, cols = np.nonzero(mask)
        u, v, _ = truth.palm_uv_depth(q)
        errors.append(np.hypot(cols.mean() - u, rows.mean() - v))
        if len(errors) == 50:
            break
    assert len(errors) == 50
    assert np.median(errors) < 1.5, f"median {np.median(errors):.2f} px"


def test_depth_image_is_metres_along_the_optical_axis(kinematic_world, truth):
    context = kinematic_world.create_context()
    u, v, depth = truth.palm_uv_depth(np.array(kinematic_world.config.home_q))
    image = kinematic_world.port("depth_image").Eval(context).data[:, :, 0]
    seen = image[int(round(v)) - 1:int(round(v)) + 2, int(round(u)) - 1:int(round(u)) + 2]
    assert np.min(np.abs(seen - depth)) < 0.03  # the marker's near surface, within its 2.8 cm radius


def test_image_jacobian_matches_finite_differences(truth):
    q = np.array(truth.config.home_q)
    J = truth.image_jacobian(q)
    h = 1e-6
    numeric = np.column_stack([(truth.palm_uv_depth(q + h * e) - truth.palm_uv_depth(q - h * e)) / (2 * h)
                               for e in np.eye(7)])
    assert J.shape == (3, 7)
    assert np.allclose(J, numeric, rtol=1e-5, atol=1e-4)


def test_the_self_collision_check_asks_about_the_robot_alone(truth):
    fingers_in_table = np.array([-0.51, -0.04, 0.02, 0.76, -0.43, 1.54, -0.62])  # the table is not the robot
    assert not truth.config_collision_free(fingers_in_table) and truth.self_collision_free(fingers_in_table)
    folded = np.array([0.16, 0.98, -1.05, 1.58, 2.89, -0.08, -0.44])  # an Exp 13 servo's goal: forearm in the pedestal
    assert not truth.self_collision_free(folded) and not truth.config_collision_free(folded)
    assert truth.self_collision_free(np.asarray(truth.config.home_q))


def test_segment_check_catches_a_collision_between_free_endpoints(truth):
    q_above = palm_inverse_kinematics(truth, [0.7, 0.1, truth.config.scene.table_top_z + 0.15], truth.config.home_q)
    assert q_above is not None and truth.config_collision_free(q_above)
    below = q_above.copy()
    below[1] += 0.6  # s1 down: the hand goes into the table
    assert not truth.config_collision_free(below)
    assert not truth.segment_collision_free(q_above, below)
    # Two free configurations whose straight joint-space motion passes through a collision.
    rng = np.random.default_rng(0)
    lower, upper = truth.joint_limits()
    for _ in range(5000):
        a, b = rng.uniform(lower, upper, (2, 7))
        if truth.config_collision_free(a) and truth.config_collision_free(b) \
                and not truth.config_collision_free((a + b) / 2):
            break
    else:
        pytest.fail("no free pair with a colliding midpoint found")
    assert not truth.segment_collision_free(a, b)
    assert truth.segment_collision_free(q_above, q_above + 0.01)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_block_placements_are_in_view_apart_and_unoccluded(seed):
    config = WorldConfig(scene=SceneSettings(blocks=["red", "green", "blue"]))
    world, truth = build_world(config), GroundTruth(config)
    poses = sample_unoccluded_placements(world, truth, np.random.default_rng(seed))
    again = sample_unoccluded_placements(world, truth, np.random.default_rng(seed))
    assert all(np.allclose(poses[c].GetAsMatrix4(), again[c].GetAsMatrix4()) for c in poses)  # seeded
    context = world.create_context(block_poses=poses)
    assert all(f > 0.9 for f in visible_fractions(world, context, truth).values())
    for c, X in world.block_poses(context).items():
        assert np.allclose(X.GetAsMatrix4(), poses[c].GetAsMatrix4())


@pytest.mark.parametrize("path, observe, words", [
    (np.zeros((2, 7)), None, "(k, 8)"),
    (np.full((1, 8), np.nan), None, "finite"),
    (np.zeros((2, 8)), [True], "one flag per waypoint"),
])
def test_the_agent_refuses_a_path_it_cannot_follow_in_one_line(path, observe, words):
    world = build_world(WorldConfig(mode="kinematic"))
    context = world.agent.GetMyMutableContextFromRoot(world.create_context())
    with pytest.raises(ValueError) as error:
        world.agent.set_path(context, path, observe)
    assert words in str(error.value) and "\n" not in str(error.value)


def test_a_path_given_joint_speeds_moves_each_joint_at_up_to_its_own():
    """Exp 13's carry: a segment takes as long as its slowest joint needs at its own speed; any other path
    bounds the fastest joint at max_joint_speed (1 rad/s)."""
    config = WorldConfig(mode="dynamic", scene=SceneSettings(blocks=[], palm_marker=False))
    world = build_world(config, log_commands=True)
    simulator = Simulator(world.diagram)
    context = simulator.get_mutable_context()
    home = np.r_[config.home_q, 100.0]
    target = home + np.r_[0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.8, 0.0]  # s0 0.2 s at 1.5 rad/s, w2 0.2 s at 4
    arrivals = []
    for speeds in (None, [1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0]):
        world.reset(context, home[:7], 100.0)
        context.SetTime(0.0)
        simulator.Initialize()
        assert follow_path(world, simulator, target[None], joint_speeds=speeds, prompt=True)
        times, commands = world.command_log(context)
        arrivals.append(times[np.flatnonzero(np.abs(commands.T - target).max(axis=1) < 1e-9)[0]])
    assert arrivals[0] == pytest.approx(0.8, abs=0.03) and arrivals[1] == pytest.approx(0.2, abs=0.03)
    agent_context = world.agent.GetMyMutableContextFromRoot(context)
    with pytest.raises(ValueError, match="joint speeds are 7 positive rad/s") as error:
        world.agent.set_path(agent_context, target[None], joint_speeds=[1.0] * 6)
    assert "\n" not in str(error.value)
