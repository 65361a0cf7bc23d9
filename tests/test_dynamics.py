"""The dynamic world: PD tracking, the Palmar reflex grasp, and a swipe that bumps a block."""
import dataclasses

import numpy as np
import pytest
from conftest import random_valid_configurations
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from pps_drake.config import ReflexSettings, SceneSettings
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.models import HAND_BODIES, block_pose_on_table
from pps_drake.sim.scene_ik import palm_inverse_kinematics
from pps_drake.sim.world import build_world, follow_path


def command(q, aperture=100.0):
    return np.concatenate([q, [aperture]])


def start(world, **kwargs):
    simulator = Simulator(world.diagram, world.create_context(**kwargs))
    simulator.Initialize()
    return simulator, simulator.get_mutable_context()


def test_arm_reaches_commanded_configurations_within_a_hundredth_of_a_radian(dynamic_config, truth):
    config = dataclasses.replace(dynamic_config, scene=SceneSettings(blocks=[]))
    world = build_world(config)
    home = np.array(config.home_q)
    targets = [q for q in random_valid_configurations(truth, 40, seed=5)[::8]
               if truth.segment_collision_free(home, q)][:4]
    assert len(targets) >= 3
    simulator, context = start(world)
    for target in targets:
        assert follow_path(world, simulator, np.array([command(target), command(home)]))
    for target in targets:  # each from home, measured on arrival
        assert follow_path(world, simulator, np.array([command(target)]))
        error = np.abs(world.robot_positions(context)[:7] - target)
        assert error.max() < 0.01, f"joint errors {error.round(4)}"
        assert follow_path(world, simulator, np.array([command(home)]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reflex_grasps_a_block_between_the_open_fingers_and_carries_it(dynamic_config, seed):
    world, truth = build_world(dynamic_config), GroundTruth(dynamic_config)
    rng = np.random.default_rng(seed)
    x, y = rng.uniform([0.6, -0.1], [0.85, 0.3])
    top = dynamic_config.scene.table_top_z
    q_grasp = palm_inverse_kinematics(truth, [x, y, top + 0.075], dynamic_config.home_q, seed=seed)
    q_lift = palm_inverse_kinematics(truth, [x, y, top + 0.175], q_grasp, seed=seed)
    q_carry = palm_inverse_kinematics(truth, [x - 0.1, y + 0.05, top + 0.175], q_lift, seed=seed)
    assert q_grasp is not None and q_lift is not None and q_carry is not None
    block = block_pose_on_table(dynamic_config.scene, x, y, rng.uniform(-np.pi, np.pi))
    simulator, context = start(world, q=q_grasp, block_poses={"red": block})
    assert world.port("palmar_signal").Eval(context)[0] == 1.0  # the block stands in the beam
    assert follow_path(world, simulator, np.array([command(q_grasp)]))
    aperture = world.port("proprioception").Eval(context)[7]
    assert world.port("reflex_active").Eval(context)[0] == 1.0
    assert 20.0 < aperture < 80.0, f"fingers should close onto the 3.5 cm block, aperture {aperture:.1f} %"
    block_before = world.block_poses(context)["red"].translation()
    palm_before = truth.palm_point(world.robot_positions(context)[:7])
    assert follow_path(world, simulator, np.array([command(q_lift), command(q_carry)]))
    block_after = world.block_poses(context)["red"].translation()
    palm_after = truth.palm_point(world.robot_positions(context)[:7])
    assert block_after[2] - block_before[2] > 0.09  # lifted 10 cm
    assert np.linalg.norm((block_after - block_before) - (palm_after - palm_before)) < 0.015  # moved with the hand
    log = world.contact_monitor.log(world.contact_monitor.GetMyContextFromRoot(context))
    assert log.hand_touched("red", HAND_BODIES)
    # The next trial in the same context, the block far from the hand: no touch from the last one's end.
    world.reset(context, dynamic_config.home_q, 100.0, {"red": block_pose_on_table(dynamic_config.scene, 0.9, -0.2)})
    context.SetTime(0.0)
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    assert not world.contact_monitor.log(world.contact_monitor.GetMyContextFromRoot(context)).touched_by


def test_a_prompt_path_ends_at_the_agents_next_update_after_its_last_percept(dynamic_config, truth):
    """`follow_path(prompt=True)` makes the first move exactly as before and takes the same percept; only
    the world stops sooner, within one update period of it, where by default it runs on to its next 0.2 s
    check, so each later move starts sooner."""
    config = dataclasses.replace(dynamic_config, scene=SceneSettings(blocks=[]))
    home = np.array(config.home_q)
    targets = [q for q in random_valid_configurations(truth, 40, seed=7)[::8]
               if truth.segment_collision_free(home, q)][:3]
    assert len(targets) == 3
    period = config.agent.update_period

    def moves(prompt: bool) -> tuple[list, list, float]:
        percepts, overruns = [], []
        world = build_world(config, on_percept=percepts.append)
        simulator, context = start(world)
        for target in targets:
            assert follow_path(world, simulator, np.array([command(target)]), prompt=prompt)
            overruns.append(context.get_time() - percepts[-1].time)
        return percepts, overruns, context.get_time()

    (late, late_overruns, late_end), (prompt, prompt_overruns, prompt_end) = moves(False), moves(True)
    assert prompt_end < late_end
    assert abs(late_end / (10 * period) - round(late_end / (10 * period))) < 1e-6  # at one of its 0.2 s checks
    assert late[0].time == prompt[0].time and np.allclose(late[0].q, prompt[0].q)  # the same first move
    assert all(a.time < b.time for a, b in zip(prompt[1:], late[1:]))  # each later move started sooner
    assert all(-1e-9 <= o <= period + 1e-9 for o in prompt_overruns), prompt_overruns
    assert sum(late_overruns) > sum(prompt_overruns) + period, late_overruns


def test_a_side_swipe_bumps_the_block_and_the_fingers_stay_open_without_the_reflex(dynamic_config):
    config = dataclasses.replace(dynamic_config, reflex=ReflexSettings(enabled=False))
    world, truth = build_world(config), GroundTruth(config)
    top = config.scene.table_top_z
    x, y = 0.75, 0.15
    # The palm sweeps along -y through the block at its mid-height, the fingers' travel along y so that
    # the leading finger meets it side on.
    path, q = [], np.array(config.home_q)
    for yy in np.linspace(y + 0.15, y - 0.15, 7):
        q = palm_inverse_kinematics(truth, [x, yy, top + 0.055], q, finger_axis=[0, 1, 0])
        assert q is not None
        path.append(command(q))
    simulator, context = start(world, q=path[0][:7], block_poses={"red": block_pose_on_table(config.scene, x, y)})
    before = world.block_poses(context)["red"]
    assert follow_path(world, simulator, np.array(path[1:]))
    after = world.block_poses(context)["red"]
    moved = np.linalg.norm(after.translation() - before.translation())
    tilt = np.degrees(np.arccos(np.clip(after.rotation().matrix()[2, 2], -1.0, 1.0)))
    assert moved > 0.02 or tilt > 20.0, f"moved {moved:.3f} m, tilted {tilt:.0f} deg"
    log = world.contact_monitor.log(world.contact_monitor.GetMyContextFromRoot(context))
    assert log.hand_touched("red", HAND_BODIES)
    assert world.port("reflex_active").Eval(context)[0] == 0.0
    assert world.port("proprioception").Eval(context)[7] > 95.0
    world.reset(context, path[0][:7])  # the next trial's log starts empty
    assert not world.contact_monitor.log(world.contact_monitor.GetMyContextFromRoot(context)).touched_by


def test_contact_monitor_is_silent_when_nothing_touches(dynamic_config):
    world = build_world(dynamic_config)
    simulator, context = start(world, block_poses={"red": block_pose_on_table(dynamic_config.scene, 0.9, -0.2)})
    simulator.AdvanceTo(0.5)
    log = world.contact_monitor.log(world.contact_monitor.GetMyContextFromRoot(context))
    assert not log.touched_by
    assert world.port("reflex_active").Eval(context)[0] == 0.0


@pytest.mark.parametrize("lying", [False, True], ids=["standing", "lying on its side"])
def test_a_block_at_rest_on_the_table_stays_put_on_its_face(dynamic_config, lying):
    """The table top is compliant, so the block rests on a contact patch over its whole face. With point
    contact between two rigid boxes it rested on one corner point, and lying it sank 8 mm into the table
    and crept 3 mm a second: a block that no one touched would have been seen to move."""
    world = build_world(dynamic_config)
    scene = dynamic_config.scene
    half = (scene.block_size[0] if lying else scene.block_size[2]) / 2
    turn = RollPitchYaw(0.0, np.pi / 2 if lying else 0.0, 0.4)
    pose = RigidTransform(turn, [0.8, -0.1, scene.table_top_z + half + 5e-4])  # 0.5 mm above the top
    simulator, context = start(world, block_poses={"red": pose})
    simulator.AdvanceTo(0.5)  # it settles onto the table
    settled = world.block_poses(context)["red"]
    simulator.AdvanceTo(2.5)
    after = world.block_poses(context)["red"]
    assert abs(settled.translation()[2] - (scene.table_top_z + half)) < 5e-4  # on the table, not in it
    assert np.linalg.norm(after.translation() - settled.translation()) < 1e-4  # at rest, not creeping
    assert np.abs(after.rotation().matrix() - settled.rotation().matrix()).max() < 1e-3  # nor turning
