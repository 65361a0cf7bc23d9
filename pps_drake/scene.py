"""`pps-drake scene`: the home pose with three blocks, as the camera sees it, and the numbers behind it."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import cv2
import numpy as np

from pps_drake.config import BLOCK_COLORS, JOINT_NAMES, WorldConfig, dump_config
from pps_drake.experiments.placement import sample_unoccluded_placements
from pps_drake.fileio import write_atomic, write_json, write_png
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.world import build_world


def false_color_depth(depth: np.ndarray) -> np.ndarray:
    """Depth (metres, inf where nothing) as an RGB image: near red, far blue, nothing black."""
    finite = np.isfinite(depth)
    out = np.zeros(depth.shape + (3,), np.uint8)
    if finite.any():
        lo, hi = depth[finite].min(), depth[finite].max()
        scaled = np.zeros(depth.shape, np.uint8)
        scaled[finite] = np.round(255 * (hi - depth[finite]) / max(hi - lo, 1e-9)).astype(np.uint8)
        colored = cv2.cvtColor(cv2.applyColorMap(scaled, cv2.COLORMAP_JET), cv2.COLOR_BGR2RGB)
        out[finite] = colored[finite]
    return out


def false_color_labels(labels: np.ndarray) -> np.ndarray:
    """Each render label in its own colour (a fixed hash of the label); reserved labels black."""
    labels = labels.astype(np.int64)
    rng = np.random.default_rng(12345)
    palette = rng.integers(40, 256, size=(int(labels.max()) + 1, 3), dtype=np.uint8)
    out = palette[labels]
    out[labels >= 32000] = 0  # Drake's reserved labels (empty, don't care, unspecified)
    return out


def write_scene(out_dir: str | Path, config: WorldConfig, seed: int = 0) -> dict:
    """Render the home pose with three seeded, unoccluded blocks; write images, scene.json and the config."""
    out = Path(out_dir)
    config = dataclasses.replace(config, mode="kinematic",
                                 scene=dataclasses.replace(config.scene, blocks=list(BLOCK_COLORS)))
    world = build_world(config)
    truth = GroundTruth(config)
    poses = sample_unoccluded_placements(world, truth, np.random.default_rng(seed))
    context = world.create_context(block_poses=poses)
    rgb = np.array(world.port("color_image").Eval(context).data[:, :, :3])
    depth = np.array(world.port("depth_image").Eval(context).data[:, :, 0])
    labels = np.array(world.port("label_image").Eval(context).data[:, :, 0])
    write_png(out / "rgb.png", rgb)
    write_png(out / "depth.png", false_color_depth(depth))
    write_png(out / "label.png", false_color_labels(labels))
    lower, upper = truth.joint_limits()
    home = np.asarray(config.home_q)
    scene = {
        "seed": seed,
        "camera": {"width": truth.width, "height": truth.height, "fx": truth.fx, "fy": truth.fy,
                   "cx": truth.cx, "cy": truth.cy, "pose": truth.X_WC.GetAsMatrix4().tolist(),
                   "pose_frame": "X_WC: camera frame in world (+z forward, +x right, +y down)"},
        "joints": {"names": list(JOINT_NAMES), "lower": lower.tolist(), "upper": upper.tolist()},
        "home_q": home.tolist(),
        "home_aperture": config.home_aperture,
        "palm_uv_depth": truth.palm_uv_depth(home).tolist(),
        "palm_uv_depth_note": "ground truth: the palm point projected through the camera (u, v px; depth m)",
        "blocks": {c: {"xyz": X.translation().tolist(), "yaw": float(np.arctan2(X.rotation().matrix()[1, 0],
                                                                                 X.rotation().matrix()[0, 0]))}
                   for c, X in poses.items()},
    }
    write_json(out / "scene.json", scene)
    write_atomic(out / "config.yaml", dump_config(config))
    return scene
