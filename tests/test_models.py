"""The robot and scene models: written from the published numbers, loadable through the package map."""
import subprocess
import sys

import numpy as np
import pytest
from conftest import FACTS, REPO
from pydrake.multibody.plant import MultibodyPlant

from pps_drake.config import FINGER_STROKE, JOINT_NAMES, NEUTRAL_Q, SceneSettings
from pps_drake.errors import ModelError
from pps_drake.sim.models import (
    BLOCK_SIZE,
    FLOOR_URL,
    MARKER_URL,
    ROBOT_URL,
    TABLE_URL,
    add_scene,
    block_url,
    load_model,
    make_parser,
    models_dir,
    robot_joints,
)


def finalized_plant(blocks=("red", "green", "blue")):
    plant = MultibodyPlant(0.0)
    models = add_scene(plant, SceneSettings(blocks=list(blocks)))
    plant.Finalize()
    return plant, models


def test_committed_urdf_is_what_the_generator_writes_from_the_facts(facts, tmp_path):
    out = tmp_path / "baxter.urdf"
    subprocess.run([sys.executable, str(REPO / "tools" / "write_baxter_urdf.py"), str(FACTS), str(out)], check=True)
    assert out.read_text() == (models_dir() / "baxter_left_arm.urdf").read_text()


def test_arm_joints_carry_the_published_origins_axes_and_limits(facts):
    plant, models = finalized_plant(blocks=())
    published = {j["name"]: j for j in facts["chain_joints"]}
    for joint in robot_joints(plant, models.robot)[:7]:
        j = published[joint.name()]
        assert joint.position_lower_limits()[0] == pytest.approx(j["lower"])
        assert joint.position_upper_limits()[0] == pytest.approx(j["upper"])
        assert joint.velocity_upper_limits()[0] == pytest.approx(j["velocity"])
        assert np.allclose(joint.revolute_axis(), j["axis"])
        assert np.allclose(joint.frame_on_parent().GetFixedPoseInBodyFrame().translation(), j["origin_xyz"])
        actuator = next(plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices(models.robot)
                        if plant.get_joint_actuator(a).joint().name() == joint.name())
        assert actuator.effort_limit() == pytest.approx(j["effort"])
        assert joint.default_damping() == pytest.approx(j["damping"])
    fingers = robot_joints(plant, models.robot)[7:]
    assert fingers[0].position_upper_limits()[0] == pytest.approx(FINGER_STROKE)
    assert fingers[1].position_lower_limits()[0] == pytest.approx(-FINGER_STROKE)


@pytest.mark.parametrize("pose", ["neutral", "untuck", "tuck", "zero"])
def test_forward_kinematics_matches_the_published_derived_endpoint(facts, pose):
    plant, models = finalized_plant(blocks=())
    context = plant.CreateDefaultContext()
    q = np.zeros(7) if pose == "zero" else np.array(facts["poses_rad"][pose]["values"])
    for joint, value in zip(robot_joints(plant, models.robot), q):
        joint.set_angle(context, value)
    X_WBase = plant.GetFrameByName("base", models.robot).CalcPoseInWorld(context)
    endpoint = X_WBase.inverse() @ plant.GetFrameByName("left_gripper", models.robot).CalcPoseInWorld(context)
    derived = facts["derived_fk"][pose]
    assert np.allclose(endpoint.translation(), derived["left_gripper_endpoint_extended_narrow"], atol=1e-5)
    assert np.allclose(endpoint.rotation().matrix()[:, 2], derived["left_gripper_endpoint_z_axis_in_base"], atol=1e-4)


def test_masses_are_published_and_placeholder_inertias_replaced(facts):
    plant, models = finalized_plant(blocks=())
    for link in facts["chain_links"]:
        if "mass" in link:
            assert plant.GetBodyByName(link["name"], models.robot).default_mass() == pytest.approx(link["mass"])
    finger = plant.GetBodyByName("l_gripper_l_finger", models.robot)
    inertia = finger.default_spatial_inertia().CalcRotationalInertia().get_moments()
    assert finger.default_mass() == pytest.approx(0.02)
    assert np.all(inertia < 1e-4), "the source's 0.01 kg m^2 placeholder must be replaced by a box inertia"


def test_standard_poses_are_free_of_self_and_table_collision(truth, facts):
    for pose in ("neutral", "untuck"):
        assert truth.config_collision_free(np.array(facts["poses_rad"][pose]["values"]))
    assert truth.config_collision_free(np.array(truth.config.home_q))


def test_every_model_loads_through_the_package_map():
    plant = MultibodyPlant(0.0)
    parser = make_parser(plant)
    for url in (ROBOT_URL, TABLE_URL, FLOOR_URL, MARKER_URL, block_url("red"), block_url("green"), block_url("blue")):
        assert url.startswith("package://pps_drake/")
        load_model(parser, url)


def test_unknown_model_path_is_a_one_line_error():
    parser = make_parser(MultibodyPlant(0.0))
    with pytest.raises(ModelError) as error:
        load_model(parser, "package://pps_drake/no_such_model.sdf")
    message = str(error.value)
    assert "no_such_model.sdf" in message and "\n" not in message


def test_block_passes_between_open_pads_but_not_closed_ones(truth):
    plant = truth.plant
    context = truth.checker.model().CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    pads = [plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"l_gripper_{s}_finger_tip", truth.models.robot))[0]
            for s in ("l", "r")]

    def pad_gap(aperture):
        # From the pads' poses and thickness: Drake's box-box distance is wrong for parallel boxes.
        plant.SetPositions(plant_context, truth.full_q(np.zeros(7), aperture))
        query = plant.get_geometry_query_input_port().Eval(plant_context)
        X_l, X_r = (query.GetPoseInWorld(g) for g in pads)
        thickness = query.inspector().GetShape(pads[0]).depth()
        return abs((X_l.inverse() @ X_r).translation()[1]) - thickness

    assert pad_gap(0.0) == pytest.approx(0.016, abs=1e-6)  # published: 0.016 closed, 0.057666 open
    assert pad_gap(100.0) == pytest.approx(0.057666, abs=1e-5)
    assert pad_gap(100.0) > BLOCK_SIZE[0] * np.sqrt(2) > BLOCK_SIZE[0] > pad_gap(0.0)


def test_neutral_is_baxters_published_neutral(facts):
    assert list(NEUTRAL_Q) == facts["poses_rad"]["neutral"]["values"]
    assert list(JOINT_NAMES) == facts["left_arm_joint_order"]
