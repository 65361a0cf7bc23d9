"""Cost of a reach trial: the agent's trial against a bare Drake simulation of the same commanded motion.

    python benchmarks/bench_reach.py --graph runs/graph.npz [--trials 5] [--seed 0]

For each trial (Exp. 3 style: a random final node, one block), the agent's run is timed, and its commanded
configuration is logged. The bare run replays that command through a TrajectorySource into the same
plant (same scene, PD gains, time step) with no agent, camera, beam or reflex. Target: the agent adds
under 30 %.
"""
import argparse
import json
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain, Multiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig

from pps_drake.config import RunConfig
from pps_drake.graph import PPSGraph
from pps_drake.models import add_scene
from pps_drake.palmar import fingers_from_aperture
from pps_drake.trials import ReachWorld
from pps_drake.models import robot_joints
from pps_drake.world import add_controllers


def command_to_joints() -> np.ndarray:
    """9x8: (7 angles, aperture %) -> (7 angles, l and r finger positions); linear in the aperture."""
    m = np.zeros((9, 8))
    m[:7, :7] = np.eye(7)
    m[7:, 7] = fingers_from_aperture(100.0) / 100.0
    return m


def bare_seconds(config, poses, times, commands) -> float:
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=config.control.time_step,
                                                      discrete_contact_approximation="sap",
                                                      contact_model="hydroelastic_with_fallback"), builder)
    models = add_scene(plant, config.scene)
    add_controllers(plant, models, config)
    plant.Finalize()
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(times, commands)))
    joints = builder.AddSystem(MatrixGain(command_to_joints()))
    mux = builder.AddSystem(Multiplexer([9, 9]))
    zeros = builder.AddSystem(ConstantVectorSource(np.zeros(9)))
    builder.Connect(source.get_output_port(), joints.get_input_port())
    builder.Connect(joints.get_output_port(), mux.get_input_port(0))
    builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
    builder.Connect(mux.get_output_port(), plant.get_desired_state_input_port(models.robot))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for joint, value in zip(robot_joints(plant, models.robot), command_to_joints() @ commands[:, 0]):
        if joint.type_name() == "prismatic":
            joint.set_translation(plant_context, value)
        else:
            joint.set_angle(plant_context, value)
    for color, X in poses.items():
        plant.SetFreeBodyPose(plant_context, plant.GetBodyByName(f"{color}_block"), X)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(times[-1])
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graph", required=True)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = RunConfig(seed=args.seed)
    graph = PPSGraph.load(args.graph)
    runner = ReachWorld(config, graph, ["red"], log_commands=True)
    rows = []
    for i in range(args.trials):
        rng = np.random.default_rng([args.seed, 99, i])
        poses = runner.place_blocks(rng)
        n_f = int(rng.integers(graph.n_nodes))
        start = time.perf_counter()
        record = runner.trial(poses, lambda objects: (n_f, None, {}))
        agent_wall = time.perf_counter() - start
        times, commands = runner.world.command_log(runner.context)
        keep = np.concatenate([[True], np.diff(times) > 0])
        bare = bare_seconds(runner.config, poses, times[keep], commands[:, keep])
        rows.append({"sim_seconds": round(record["sim_time"], 1), "agent_wall_s": round(agent_wall, 2),
                     "bare_wall_s": round(bare, 2), "agent_adds": round(agent_wall / bare - 1, 3)})
        print(json.dumps(rows[-1]), flush=True)
    adds = [r["agent_adds"] for r in rows]
    print(json.dumps({"trials": len(rows), "median_agent_adds_fraction": float(np.median(adds)),
                      "mean_wall_s_per_trial": float(np.mean([r["agent_wall_s"] for r in rows]))}, indent=2))


if __name__ == "__main__":
    main()
