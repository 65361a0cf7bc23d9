"""Speed of the world's building blocks, measured on this machine.

    python benchmarks/bench_world.py [--frames 200] [--checks 2000] [--sim-seconds 6]

Prints: ms per rendered frame (colour + depth + label, 160x120, RenderEngineVtk), us per configuration
collision check and per straight-segment check (SceneGraphCollisionChecker), the reachable fraction of
the table top, and the real-time factor of the dynamic simulation while the hand sweeps through three
blocks.
"""
import argparse
import json
import time

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.systems.analysis import Simulator

from pps_drake.config import SceneSettings, WorldConfig
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.models import block_pose_on_table
from pps_drake.sim.scene_ik import palm_inverse_kinematics
from pps_drake.sim.world import build_world, follow_path


def render_ms(frames: int) -> float:
    world = build_world(WorldConfig(mode="kinematic", scene=SceneSettings(blocks=["red", "green", "blue"])))
    truth = GroundTruth(world.config)
    rng = np.random.default_rng(0)
    lower, upper = truth.joint_limits()
    qs = np.clip(np.array(world.config.home_q) + rng.normal(0, 0.2, (frames, 7)), lower, upper)
    context = world.create_context()  # one context, as in a run: each new one clones the renderer
    world.port("color_image").Eval(context)  # the renderer's first frame sets it up
    start = time.perf_counter()
    for q in qs:
        world.place(context, q)
        for name in ("color_image", "depth_image", "label_image"):
            world.port(name).Eval(context)
    return 1e3 * (time.perf_counter() - start) / frames


def collision_us(checks: int) -> tuple[float, float]:
    truth = GroundTruth(WorldConfig())
    rng = np.random.default_rng(1)
    lower, upper = truth.joint_limits()
    qs = rng.uniform(lower, upper, (checks, 7))
    start = time.perf_counter()
    for q in qs:
        truth.config_collision_free(q)
    per_config = 1e6 * (time.perf_counter() - start) / checks
    # Segments as babbling makes them: eq. 9 steps (sigma = 0.1 range) from free configurations.
    free = [q for q in qs if truth.config_collision_free(q)][: checks // 4]
    steps = [np.clip(q + rng.normal(0, 0.1 * (upper - lower)), lower, upper) for q in free]
    start = time.perf_counter()
    for a, b in zip(free, steps):
        truth.segment_collision_free(a, b)
    return per_config, 1e6 * (time.perf_counter() - start) / len(free)


def table_reachable_fraction(grid: int = 9) -> float:
    """Fraction of a grid over the table top that the palm reaches 5 cm above the top (IK, collision free)."""
    config = WorldConfig()
    truth = GroundTruth(config)
    plant = truth.plant
    context = truth.checker.model().CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    palm = plant.GetFrameByName("left_palm", truth.models.robot)
    rng = np.random.default_rng(2)
    lower, upper = truth.joint_limits()
    half = 0.913 / 2 - 0.02
    cx, cy = config.scene.table_xy
    reached = []
    for x in np.linspace(cx - half, cx + half, grid):
        for y in np.linspace(cy - half, cy + half, grid):
            target = np.array([x, y, config.scene.table_top_z + 0.05])
            ok = False
            for _ in range(6):
                ik = InverseKinematics(plant, plant_context)
                ik.AddPositionConstraint(palm, np.zeros(3), plant.world_frame(), target - 0.01, target + 0.01)
                ik.AddMinimumDistanceLowerBoundConstraint(0.005)
                ik.get_mutable_prog().SetInitialGuess(ik.q(), truth.full_q(rng.uniform(lower, upper)))
                if Solve(ik.prog()).is_success():
                    ok = True
                    break
            reached.append(ok)
    return float(np.mean(reached))


def sweep_real_time_factor(sim_seconds: float) -> float:
    config = WorldConfig(mode="dynamic", scene=SceneSettings(blocks=["red", "green", "blue"]))
    world, truth = build_world(config), GroundTruth(config)
    top = config.scene.table_top_z
    ys = (0.25, 0.1, -0.05)
    poses = {c: block_pose_on_table(config.scene, 0.72, y) for c, y in zip(("red", "green", "blue"), ys)}
    path, q = [], np.array(config.home_q)
    for y in np.linspace(0.35, -0.15, 9):
        q = palm_inverse_kinematics(truth, [0.72, y, top + 0.055], q, finger_axis=[0, 1, 0])
        if q is None:
            raise RuntimeError(f"no sweep configuration found at y = {y:.2f}")
        path.append(np.concatenate([q, [100.0]]))
    simulator = Simulator(world.diagram, world.create_context(q=path[0][:7], block_poses=poses))
    simulator.Initialize()
    context = simulator.get_mutable_context()
    start_wall, start_sim = time.perf_counter(), context.get_time()
    follow_path(world, simulator, np.array(path[1:]), max_time=sim_seconds)
    return (context.get_time() - start_sim) / (time.perf_counter() - start_wall)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--checks", type=int, default=2000)
    parser.add_argument("--sim-seconds", type=float, default=6.0)
    args = parser.parse_args()
    per_config, per_segment = collision_us(args.checks)
    figures = {"collision_us_per_configuration": round(per_config, 1),
               "collision_us_per_segment_eq9_step": round(per_segment, 1)}
    print(json.dumps(figures), flush=True)
    for name, measure in (("render_ms_per_frame_rgb_depth_label", lambda: render_ms(args.frames)),
                          ("dynamic_real_time_factor_sweep_through_3_blocks",
                           lambda: sweep_real_time_factor(args.sim_seconds)),
                          ("table_top_reachable_fraction", table_reachable_fraction)):
        figures[name] = round(measure(), 3)
        print(json.dumps({name: figures[name]}), flush=True)
    print(json.dumps(figures, indent=2))

if __name__ == "__main__":
    main()
