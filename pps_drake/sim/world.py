"""The simulated world as one Drake Diagram, in either of two modes from one description.

- kinematic: no dynamics. The robot is placed at the commanded configuration
  (MultibodyPositionToGeometryPose drives SceneGraph). For babbling in the empty scene.
- dynamic: a discrete MultibodyPlant (SAP) with contact; the arm and fingers track the command through
  the plant's joint PD controllers. For bumping and grasping. The camera renders a copy of the scene
  (a plant of its own, posed from the simulated plant's positions) that is posed only when an image
  is asked for: a renderer in the simulated SceneGraph would have its poses updated at every contact
  step, a quarter of a step's time, though the agent looks only at its nodes.

In both, the agent (a LeafSystem) sees `proprioception`, `color_image`, `depth_image` and
`palmar_signal`, and outputs `commanded_configuration`; the Palmar reflex sits between that command and
the joints. The diagram exports those ports under the same names, plus `label_image` and
`reflex_active` for inspection (the agent is not wired to them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    MakeRenderEngineVtk,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    RenderEngineVtkParams,
    SceneGraph,
    SceneGraphConfig,
)
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, MatrixGain, Multiplexer, TrajectorySource
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.systems.sensors import RgbdSensor

from pps_drake.agent.system import Agent
from pps_drake.config import WorldConfig
from pps_drake.sim.camera import RENDERER, camera_config, camera_pose
from pps_drake.sim.contacts import ContactMonitor
from pps_drake.sim.models import SceneModels, add_scene, robot_joints
from pps_drake.sim.palmar import (
    PalmarBeamSensor,
    PalmarReflex,
    fingers_from_aperture,
    pad_inner_faces,
    proprioception_matrix,
)


# ---- systems of the kinematic mode ------------------------------------------------------------------
class KinematicPlacement(LeafSystem):
    """Full plant positions from the robot's 9 joint positions; everything else from a parameter."""

    def __init__(self, plant: MultibodyPlant, robot_position_indices: np.ndarray):
        super().__init__()
        self._indices = np.asarray(robot_position_indices)
        self._input = self.DeclareVectorInputPort("robot_positions", len(self._indices))
        self._others = self.DeclareNumericParameter(BasicVector(plant.GetDefaultPositions()))
        self.DeclareVectorOutputPort("plant_positions", plant.num_positions(), self._calc)

    def set_positions(self, context, q_full: np.ndarray) -> None:
        context.get_mutable_numeric_parameter(self._others).SetFromVector(q_full)

    def positions(self, context) -> np.ndarray:
        return context.get_numeric_parameter(self._others).value().copy()

    def _calc(self, context, output) -> None:
        q = context.get_numeric_parameter(self._others).value().copy()
        q[self._indices] = self._input.Eval(context)
        output.SetFromVector(q)


# ---- the world --------------------------------------------------------------------------------------
@dataclass
class World:
    """The diagram and handles to its parts. Make contexts with `create_context`."""
    config: WorldConfig
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    models: SceneModels
    agent: Agent | None  # None when the world replays a trajectory instead
    camera: RgbdSensor
    beam: PalmarBeamSensor
    reflex: PalmarReflex
    contact_monitor: ContactMonitor | None
    placement: KinematicPlacement | None
    robot_position_indices: np.ndarray
    _plant_scratch: Context
    command_logger: object = None
    meshcat_visualizer: object = None  # a MeshcatVisualizer, if the world was built with a Meshcat

    def command_log(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """(times (k,), commands (8, k)) logged so far, if the world was built with log_commands."""
        log = self.command_logger.FindLog(context)
        return log.sample_times().copy(), log.data().copy()

    @property
    def mode(self) -> str:
        return self.config.mode

    def create_context(self, q: np.ndarray | None = None, aperture: float | None = None,
                       block_poses: dict[str, RigidTransform] | None = None) -> Context:
        """A fresh context, `reset` to the robot at q (default home) and the blocks posed.

        Contexts are costly to make (each clones the renderer): reuse one with `reset` or `place`.
        """
        context = self.diagram.CreateDefaultContext()
        self.reset(context, q, aperture, block_poses)
        return context

    def reset(self, context: Context, q: np.ndarray | None = None, aperture: float | None = None,
              block_poses: dict[str, RigidTransform] | None = None) -> None:
        """Start a trial: the robot placed, the blocks posed (if given), the contact log cleared."""
        self.place(context, q, aperture)
        if block_poses:
            self.set_block_poses(context, block_poses)
        if self.contact_monitor is not None:
            self.contact_monitor.reset(self.contact_monitor.GetMyMutableContextFromRoot(context))
        if self.command_logger is not None:
            self.command_logger.FindMutableLog(context).Clear()

    def place(self, context: Context, q: np.ndarray | None = None, aperture: float | None = None) -> None:
        """Put the robot at q (7,) and aperture, at rest, with the agent holding that command and no path."""
        q = np.asarray(self.config.home_q if q is None else q, float)
        aperture = self.config.home_aperture if aperture is None else float(aperture)
        if self.agent is not None:
            self.agent.reset(self.agent.GetMyMutableContextFromRoot(context), np.concatenate([q, [aperture]]))
        self.reflex.reset(self.reflex.GetMyMutableContextFromRoot(context), aperture)
        if self.mode == "dynamic":
            plant_context = self.plant.GetMyMutableContextFromRoot(context)
            positions = np.concatenate([q, fingers_from_aperture(aperture)])
            for joint, value in zip(robot_joints(self.plant, self.models.robot), positions):
                if joint.type_name() == "prismatic":
                    joint.set_translation(plant_context, value)
                else:
                    joint.set_angle(plant_context, value)
            self.plant.SetVelocities(plant_context, self.models.robot, np.zeros(9))

    def set_block_poses(self, context: Context, poses: dict[str, RigidTransform]) -> None:
        unknown = set(poses) - set(self.models.blocks)
        if unknown:
            raise ValueError(f"no block {sorted(unknown)} in this scene (blocks: {sorted(self.models.blocks)})")
        if self.mode == "dynamic":
            plant_context = self.plant.GetMyMutableContextFromRoot(context)
            for color, X in poses.items():
                body = self.plant.GetBodyByName(f"{color}_block", self.models.blocks[color])
                self.plant.SetFreeBodyPose(plant_context, body, X)
                self.plant.SetFreeBodySpatialVelocity(plant_context, body, SpatialVelocity.Zero())
        else:
            placement_context = self.placement.GetMyMutableContextFromRoot(context)
            self.plant.SetPositions(self._plant_scratch, self.placement.positions(placement_context))
            for color, X in poses.items():
                body = self.plant.GetBodyByName(f"{color}_block", self.models.blocks[color])
                self.plant.SetFreeBodyPose(self._plant_scratch, body, X)
            self.placement.set_positions(placement_context, self.plant.GetPositions(self._plant_scratch))

    def block_poses(self, context: Context) -> dict[str, RigidTransform]:
        if self.mode == "dynamic":
            plant_context = self.plant.GetMyContextFromRoot(context)
        else:
            plant_context = self._plant_scratch
            self.plant.SetPositions(plant_context, self.placement.positions(
                self.placement.GetMyContextFromRoot(context)))
        return {c: self.plant.GetBodyByName(f"{c}_block", m).EvalPoseInWorld(plant_context)
                for c, m in self.models.blocks.items()}

    def robot_positions(self, context: Context) -> np.ndarray:
        """The robot's 9 joint positions (7 arm, l and r finger) as simulated."""
        if self.mode == "dynamic":
            return self.plant.GetPositions(self.plant.GetMyContextFromRoot(context))[self.robot_position_indices]
        return self.reflex.GetOutputPort("robot_position_command").Eval(self.reflex.GetMyContextFromRoot(context))

    def port(self, name: str):
        return self.diagram.GetOutputPort(name)


def follow_path(world: World, simulator, waypoints: np.ndarray, observe: np.ndarray | None = None,
                max_time: float | None = None, closed_drop: float | None = None, prompt: bool = False,
                joint_speeds=None) -> bool:
    """Have the agent follow `waypoints` (k, 8) in `simulator`'s context; True if it finished in max_time.

    The default time limit allows each segment its travel time at the agent's speed plus the settle
    timeout. `closed_drop`: as `Agent.set_path`'s. The world looks whether the agent is done
    every 10 of its update periods, so a path ends up to 0.2 s after the agent's last percept, the arm
    holding still meanwhile (as Exps 1-12 ran); with `prompt`, at the agent's next update after it.
    `joint_speeds`: as `Agent.set_path`'s.
    """
    context = simulator.get_mutable_context()
    agent_context = world.agent.GetMyMutableContextFromRoot(context)
    world.agent.set_path(agent_context, waypoints, observe, closed_drop, joint_speeds)
    settings = world.config.agent
    if max_time is None:
        steps = np.vstack([world.agent.state(agent_context).command, np.atleast_2d(waypoints)])
        moves = np.abs(np.diff(steps[:, :7], axis=0))
        speed = world.agent.max_joint_speed
        if math.isinf(speed):
            travel_s = 0.0
        elif joint_speeds is None:
            travel_s = moves.max(axis=1).sum() / speed
        else:
            travel_s = (moves / np.asarray(joint_speeds, float)).max(axis=1).sum()
        max_time = travel_s + len(steps) * (settings.settle_timeout + 0.1)
    end = context.get_time() + max_time
    check = settings.update_period * (1 if prompt else 10)
    while not world.agent.is_done(agent_context) and context.get_time() < end:
        simulator.AdvanceTo(min(end, context.get_time() + check))
    return world.agent.is_done(agent_context)


def build_world(config: WorldConfig, on_percept=None, log_commands: bool = False, replay=None,
                meshcat=None) -> World:
    """Build the world's Diagram from `config` (validated here). `on_percept` receives the agent's percepts;
    `log_commands` adds a VectorLogSink of the commanded configuration at the agent's rate (`command_log`).

    `replay`, a trajectory of commanded configurations (8 rows: 7 angles and the aperture; e.g. a
    PiecewisePolynomial of a `command_log`), takes the agent's place: the same world replays the motion
    with no agent in it (`world.agent` is then None). With a `meshcat`, a MeshcatVisualizer draws the scene
    (`world.meshcat_visualizer`, e.g. to record an animation).
    """
    config.validate()
    dynamic = config.mode == "dynamic"
    builder = DiagramBuilder()
    if dynamic:
        plant_config = MultibodyPlantConfig(time_step=config.control.time_step, discrete_contact_approximation="sap",
                                            contact_model="hydroelastic_with_fallback")
        plant, scene_graph = AddMultibodyPlant(plant_config, builder)
    else:
        scene_graph = builder.AddSystem(SceneGraph(SceneGraphConfig()))
        plant = MultibodyPlant(0.0)
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    models = add_scene(plant, config.scene)
    joints = robot_joints(plant, models.robot)
    if dynamic:
        add_controllers(plant, models, config)
    plant.Finalize()
    robot_position_indices = np.array([j.position_start() for j in joints])

    rendered = add_render_copy(builder, plant, config) if dynamic else scene_graph
    rendered.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    color_camera, depth_camera = camera_config(config.camera).MakeCameras()
    camera = builder.AddSystem(RgbdSensor(rendered.world_frame_id(), camera_pose(config.camera),
                                          color_camera, depth_camera))
    camera.set_name("camera")
    builder.Connect(rendered.get_query_output_port(), camera.query_object_input_port())

    block_geometries = [g for m in models.blocks.values() for b in plant.GetBodyIndices(m)
                        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))]
    faces = pad_inner_faces(plant, models.robot, scene_graph.model_inspector())
    beam = builder.AddSystem(PalmarBeamSensor(faces, block_geometries))
    beam.set_name("palmar_beam")
    builder.Connect(scene_graph.get_query_output_port(), beam.get_input_port(0))

    reflex = builder.AddSystem(PalmarReflex(config.reflex.enabled, config.reflex.period))
    reflex.set_name("palmar_reflex")
    if replay is None:
        agent = builder.AddSystem(Agent(config.agent, (config.camera.width, config.camera.height),
                                        max_joint_speed=None if dynamic else math.inf, on_percept=on_percept))
        agent.set_name("agent")
        command = agent.GetOutputPort("commanded_configuration")
        builder.Connect(beam.GetOutputPort("palmar_signal"), agent.GetInputPort("palmar_signal"))
        builder.Connect(camera.color_image_output_port(), agent.GetInputPort("color_image"))
        builder.Connect(camera.depth_image_32F_output_port(), agent.GetInputPort("depth_image"))
    else:
        agent = None
        source = builder.AddSystem(TrajectorySource(replay))
        source.set_name("replay")
        command = source.get_output_port()
    builder.Connect(command, reflex.GetInputPort("commanded_configuration"))
    builder.Connect(beam.GetOutputPort("palmar_signal"), reflex.GetInputPort("palmar_signal"))

    proprioception = builder.AddSystem(MatrixGain(proprioception_matrix()))
    proprioception.set_name("proprioception")
    placement, contact_monitor = None, None
    if dynamic:
        # Desired state for the PD controllers: [q_d (9, actuator order = joint order), v_d = 0].
        mux = builder.AddSystem(Multiplexer([9, 9]))
        zeros = builder.AddSystem(ConstantVectorSource(np.zeros(9)))
        builder.Connect(reflex.GetOutputPort("robot_position_command"), mux.get_input_port(0))
        builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
        builder.Connect(mux.get_output_port(), plant.get_desired_state_input_port(models.robot))
        # The robot's state output is [q, v] in the instance's own order; pick q in joint order.
        instance_order = list(plant.GetPositionsFromArray(models.robot, np.arange(plant.num_positions())))
        select = np.zeros((9, plant.num_multibody_states(models.robot)))
        select[np.arange(9), [instance_order.index(j.position_start()) for j in joints]] = 1.0
        robot_q = builder.AddSystem(MatrixGain(select))
        builder.Connect(plant.get_state_output_port(models.robot), robot_q.get_input_port())
        builder.Connect(robot_q.get_output_port(), proprioception.get_input_port())
        contact_monitor = builder.AddSystem(ContactMonitor(plant, models, config.control.time_step))
        contact_monitor.set_name("contact_monitor")
        builder.Connect(plant.get_contact_results_output_port(), contact_monitor.get_input_port(0))
    else:
        placement = builder.AddSystem(KinematicPlacement(plant, robot_position_indices))
        placement.set_name("kinematic_placement")
        to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
        builder.Connect(reflex.GetOutputPort("robot_position_command"), placement.get_input_port(0))
        builder.Connect(placement.get_output_port(0), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))
        builder.Connect(reflex.GetOutputPort("robot_position_command"), proprioception.get_input_port())
    if agent is not None:
        builder.Connect(proprioception.get_output_port(), agent.GetInputPort("proprioception"))

    command_logger = None
    if log_commands:
        command_logger = LogVectorOutput(command, builder, config.agent.update_period)
        command_logger.set_name("command_log")
    visualizer = None
    if meshcat is not None:
        params = MeshcatVisualizerParams()
        params.publish_period = 1 / 30  # of simulated time
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    builder.ExportOutput(command, "commanded_configuration")
    builder.ExportOutput(proprioception.get_output_port(), "proprioception")
    builder.ExportOutput(camera.color_image_output_port(), "color_image")
    builder.ExportOutput(camera.depth_image_32F_output_port(), "depth_image")
    builder.ExportOutput(camera.label_image_output_port(), "label_image")
    builder.ExportOutput(beam.GetOutputPort("palmar_signal"), "palmar_signal")
    builder.ExportOutput(reflex.GetOutputPort("reflex_active"), "reflex_active")
    diagram = builder.Build()
    diagram.set_name("pps_world")
    return World(config=config, diagram=diagram, plant=plant, scene_graph=scene_graph, models=models,
                 agent=agent, camera=camera, beam=beam, reflex=reflex, contact_monitor=contact_monitor,
                 placement=placement, robot_position_indices=robot_position_indices,
                 _plant_scratch=plant.CreateDefaultContext(), command_logger=command_logger,
                 meshcat_visualizer=visualizer)


def add_render_copy(builder: DiagramBuilder, plant: MultibodyPlant, config: WorldConfig) -> SceneGraph:
    """A SceneGraph for the camera alone, holding a kinematic copy of `plant`'s scene posed from its state.

    The copy is built from the same description in the same order, so its positions, render labels and
    geometry poses are the simulated plant's own."""
    rendered = builder.AddSystem(SceneGraph(SceneGraphConfig()))
    rendered.set_name("render_scene_graph")
    copy = MultibodyPlant(0.0)
    copy.set_name("render_plant")
    copy.RegisterAsSourceForSceneGraph(rendered)
    add_scene(copy, config.scene)
    copy.Finalize()
    to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(copy, input_multibody_state=True))
    to_pose.set_name("render_poses")
    builder.Connect(plant.get_state_output_port(), to_pose.get_input_port())
    builder.Connect(to_pose.get_output_port(), rendered.get_source_pose_port(copy.get_source_id()))
    return rendered


def add_controllers(plant: MultibodyPlant, models: SceneModels, config: WorldConfig) -> None:
    """Joint PD gains on every actuator (SAP's built-in PD); gravity off for the robot if configured."""
    control = config.control
    # Before Finalize the per-instance index lists are empty; walk all actuators instead.
    actuators = {plant.get_joint_actuator(JointActuatorIndex(i)).joint().name(): plant.get_joint_actuator(
        JointActuatorIndex(i)) for i in range(plant.num_actuators())}
    for k, joint in enumerate(robot_joints(plant, models.robot)):
        actuator = actuators[joint.name()]
        kp, kd = (control.arm_kp[k], control.arm_kd[k]) if k < 7 else (control.finger_kp, control.finger_kd)
        actuator.set_controller_gains(PdControllerGains(p=kp, d=kd))
    if not control.robot_gravity:
        plant.mutable_gravity_field().set_enabled(models.robot, False)
        if models.marker is not None:
            plant.mutable_gravity_field().set_enabled(models.marker, False)
