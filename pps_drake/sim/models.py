"""The robot and scene models: where they live, and how one plant gets them (through Drake's PackageMap).

Both the simulated world (`world.py`) and Drake's ground truth (`ground_truth.py`) call `add_scene`, so
the two are built from the same files and poses.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from pps_drake.config import FINGER_JOINT_NAMES, JOINT_NAMES, SceneSettings
from pps_drake.errors import ModelError

PACKAGE = "pps_drake"
ROBOT_URL = f"package://{PACKAGE}/baxter_left_arm.urdf"
TABLE_URL = f"package://{PACKAGE}/table.sdf"
FLOOR_URL = f"package://{PACKAGE}/floor.sdf"
MARKER_URL = f"package://{PACKAGE}/palm_marker.sdf"
BLOCK_SIZE = (0.035, 0.035, 0.11)  # the size in models/blocks/*.sdf (scene.block_size's default)
TABLE_HALF = 0.913 / 2  # half the table top's side: must match models/table.sdf
PALM_FRAME = "left_palm"
GRIPPER_BASE_FRAME = "left_gripper_base"
HAND_BODIES = ("left_wrist", "left_hand", "left_gripper_base", "l_gripper_l_finger", "l_gripper_r_finger",
               "l_gripper_l_finger_tip", "l_gripper_r_finger_tip")


def models_dir() -> Path:
    """The folder holding package.xml: the package data `pps_drake/models` when installed, the repository's
    `models/` in a source checkout."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "models", package.parent / "models"):
        if (candidate / "package.xml").is_file():
            return candidate
    raise ModelError(f"cannot find the pps_drake models (package.xml) in {package}/models or {package.parent}/models")


def configure_package_map(package_map: PackageMap) -> PackageMap:
    """Register the `pps_drake` package (its models) with a Drake PackageMap, as manipulation's
    `ConfigurePackageMap` does; any parser or scenario loader can then resolve package://pps_drake/..."""
    if not package_map.Contains(PACKAGE):
        package_map.AddPackageXml(str(models_dir() / "package.xml"))
    return package_map


def block_url(color: str) -> str:
    return f"package://{PACKAGE}/blocks/{color}_block.sdf"


def block_sdf(color: str, size) -> str:
    """The package's block model with its box resized to `size` (x, y, z, metres) and its inertia to match
    (same mass, a solid box): SDFormat has no parameters, so another size is the same file rewritten."""
    text = (models_dir() / "blocks" / f"{color}_block.sdf").read_text()
    x, y, z = (float(v) for v in size)
    mass = float(re.search(r"<mass>([^<]+)</mass>", text).group(1))
    inertia = (f"<inertia><ixx>{mass * (y * y + z * z) / 12:.6g}</ixx><iyy>{mass * (x * x + z * z) / 12:.6g}</iyy>"
               f"<izz>{mass * (x * x + y * y) / 12:.6g}</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia>")
    text = re.sub(r"<inertia>.*?</inertia>", inertia, text, flags=re.S)
    return re.sub(r"<box><size>[^<]+</size></box>", f"<box><size>{x:g} {y:g} {z:g}</size></box>", text)


def load_block(parser: Parser, color: str, size) -> ModelInstanceIndex:
    """One block: the package's file as it is at the default size, else that file resized."""
    if tuple(float(v) for v in size) == BLOCK_SIZE:
        return load_model(parser, block_url(color))
    (instance,) = parser.AddModelsFromString(block_sdf(color, size), "sdf")
    return instance


def make_parser(plant: MultibodyPlant) -> Parser:
    parser = Parser(plant)
    configure_package_map(parser.package_map())
    return parser


def load_model(parser: Parser, url: str) -> ModelInstanceIndex:
    """Load one model by package:// URL; an unknown path or a broken file is a one-line ModelError."""
    try:
        (instance,) = parser.AddModels(url=url)
    except Exception as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ModelError(f"cannot load model {url}: {first}") from None
    return instance


@dataclass
class SceneModels:
    """Model instances of one plant's scene, by role."""
    robot: ModelInstanceIndex
    table: ModelInstanceIndex
    floor: ModelInstanceIndex
    marker: ModelInstanceIndex | None = None
    blocks: dict[str, ModelInstanceIndex] = field(default_factory=dict)


def add_scene(plant: MultibodyPlant, scene: SceneSettings, with_blocks: bool = True,
              with_marker: bool | None = None) -> SceneModels:
    """Add the robot (base welded), table, floor, optional palm marker and blocks; call before Finalize."""
    parser = make_parser(plant)
    robot = load_model(parser, ROBOT_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", robot),
                     RigidTransform(np.asarray(scene.robot_base_xyz, float)))
    table = load_model(parser, TABLE_URL)
    # The table model's top sits 0.775 m above its origin; shift it to the configured height.
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("table", table),
                     RigidTransform([scene.table_xy[0], scene.table_xy[1], scene.table_top_z - 0.775]))
    floor = load_model(parser, FLOOR_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("floor", floor))
    models = SceneModels(robot=robot, table=table, floor=floor)
    if scene.palm_marker if with_marker is None else with_marker:
        models.marker = load_model(parser, MARKER_URL)
        plant.WeldFrames(plant.GetFrameByName(PALM_FRAME, robot),
                         plant.GetFrameByName("palm_marker", models.marker))
    if with_blocks:
        for color in scene.blocks:
            models.blocks[color] = load_block(parser, color, scene.block_size)
    return models


def robot_joints(plant: MultibodyPlant, robot: ModelInstanceIndex):
    """The 7 arm joints in the paper's order, then the two finger joints."""
    return [plant.GetJointByName(n, robot) for n in JOINT_NAMES + FINGER_JOINT_NAMES]


def block_pose_on_table(scene: SceneSettings, x: float, y: float, yaw: float = 0.0) -> RigidTransform:
    """An upright block standing on the table top at world (x, y), turned by yaw about the vertical."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, yaw), [x, y, scene.table_top_z + scene.block_size[2] / 2 + 1e-4])
