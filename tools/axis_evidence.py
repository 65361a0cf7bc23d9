"""How well Exp 13's approach knows the gripper's axis, by Drake's ground truth.

    python tools/axis_evidence.py RUN_DIR

For each attempt of an Exp 13 run in RUN_DIR (a `reproduce` folder) that started from a graph node, three
angles against the gripper's true axis (Drake; it only scores here):
- turn: how far the true axis turned between the start (with the roll chosen) and the pre-grasp point,
  where the servo took the palm with the roll held and the other joints free;
- the axis the agent sees by rolling its wrist at the start (`approach.roll_axis`, the normal of the plane
  its finger line sweeps), against the true axis there, with the finger lines as the agent takes them
  (scaled (u, v, d), the depth times the agent's depth scale) and, for comparison, back-projected into
  the camera's metric frame through its intrinsics (where a plane's normal is the image of the world's);
- the direction the attempt's final motion was laid along (recorded), against the true axis at the
  pre-grasp point, in scaled (u, v, d).
Then the medians, and the last by the attempt's outcome (Drake's).
"""
import argparse
from pathlib import Path

import numpy as np
from exp13_evidence import true_axis
from exp13_folder import degrees, load_exp13_run

from pps_drake.agent.approach import ROLL, roll_axis
from pps_drake.agent.perception import finger_line
from pps_drake.experiments.runner import TrialRunner
from pps_drake.experiments.trial_world import agent_depth_scale
from pps_drake.sim.camera import camera_intrinsics
from pps_drake.sim.ground_truth import GroundTruth


def line_angle(a: np.ndarray, b: np.ndarray) -> float:
    """The angle (degrees) between two lines, whatever their senses."""
    return degrees(abs(float(np.dot(a, b))) / (np.linalg.norm(a) * np.linalg.norm(b)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    args = parser.parse_args()
    config, graph, exp13 = load_exp13_run(args.run)
    scale = agent_depth_scale(config, graph)
    fx, fy, cx, cy = camera_intrinsics(config.world.camera)
    truth, prober = GroundTruth(config.world), TrialRunner(config, graph).jacobians().prober
    R_CW = truth.X_CW.rotation().matrix()

    def true_axes(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The gripper's axis at q in scaled (u, v, d) and in the camera's frame."""
        rotation, scaled = true_axis(truth, q, scale)
        return scaled, R_CW @ rotation[:, 2]

    u, v = np.meshgrid(np.arange(config.world.camera.width), np.arange(config.world.camera.height))

    def lines_at(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The finger line the agent sees at q, as it takes it (scaled) and back-projected (camera frame)."""
        hand, depth = prober._look(q)
        scaled_line = finger_line(hand, depth, scale)
        if not hand.palm_seen:
            return scaled_line, np.full(3, np.nan)
        # `perception.finger_line`'s fit, on the pixels back-projected instead of depth-scaled
        metric_depth = np.dstack([(u - cx) * depth / fx, (v - cy) * depth / fy, depth])
        u0, v0, d0 = hand.palm_center
        points = metric_depth[hand.hand_mask & ~hand.palm_mask & np.isfinite(depth)]
        x = points - [(u0 - cx) * d0 / fx, (v0 - cy) * d0 / fy, d0]
        count = max(3, int(0.25 * np.count_nonzero(hand.palm_mask)))
        nearest = x[np.argsort(np.linalg.norm(x, axis=1))[:count]]
        return scaled_line, (np.linalg.eigh(nearest.T @ nearest)[1][:, -1] if len(nearest) >= 3 else np.full(3, np.nan))

    candidates = np.linspace(graph.meta["joint_lower"][ROLL], graph.meta["joint_upper"][ROLL], config.exp13.roll_candidates)
    rows = []
    for placement in exp13["placements"]:
        for attempt in placement["attempts"]:
            info = attempt["info"]
            if "pre_grasp" not in info or info["start"] != "graph node":
                continue
            start = graph.q[info["start_node"]].copy()
            if info.get("roll"):
                start[ROLL] = info["roll"]["w2"]
            pre_grasp = np.asarray(info["pre_grasp"]["q"], float)
            scaled_start, metric_start = true_axes(start)
            scaled_pre, metric_pre = true_axes(pre_grasp)
            turn = line_angle(metric_start, metric_pre)
            lines = np.array([lines_at(np.r_[start[:ROLL], w, start[ROLL + 1:]]) for w in candidates])
            seen_scaled = roll_axis(lines[:, 0], scaled_start)
            seen_metric = roll_axis(lines[:, 1], metric_start)
            used = line_angle(np.asarray(info["pre_grasp"]["direction"], float), scaled_pre)
            rows.append((turn, line_angle(seen_scaled, scaled_start), line_angle(seen_metric, metric_start), used,
                         attempt["grasp"]["truth"]))
            print(f"{placement['placement_index']:3d}/{attempt['attempt']}  turn {turn:5.1f}  seen at the start: "
                  f"scaled {rows[-1][1]:5.1f}, metric {rows[-1][2]:5.1f}  used at the pre-grasp point {used:5.1f}  "
                  f"({rows[-1][4]})", flush=True)
    angles = np.array([r[:4] for r in rows], float)
    turn, scaled, metric, used = np.nanmedian(angles, axis=0)
    print(f"medians over {len(rows)} attempts (deg): turn {turn:.1f}; the axis seen at the start, scaled {scaled:.1f}, "
          f"metric {metric:.1f}; the direction used at the pre-grasp point {used:.1f}")
    for outcome in ("grasp", "weak_grasp", "palmar_bump", "bump", "miss"):
        inside = [r[3] for r in rows if r[4] == outcome]
        if inside:
            print(f"  {outcome}: {len(inside)} attempts, the direction used off by {np.median(inside):.1f} at the median")


if __name__ == "__main__":
    main()
