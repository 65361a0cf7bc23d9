"""Seeded placements of upright blocks on the table: the experimenter's side of the experiments.

The paper places blocks "at randomly generated coordinates on the table in front of the robot, with
the requirement that each placement leaves all blocks unoccluded and fully within the field of
vision" (section 4.1.1). Here: uniform over the table top (inset by a margin), every block's eight
corners projected inside the image, the blocks apart on the table and apart in the image, and (with a
world to render) every block fully visible in the label image at the home pose.
"""
from __future__ import annotations

import itertools

import cv2
import numpy as np
from pydrake.math import RigidTransform

from pps_drake.config import SceneSettings
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.labels import visual_label
from pps_drake.sim.models import BLOCK_SIZE, TABLE_HALF, block_pose_on_table


def block_corners(X: RigidTransform, size=BLOCK_SIZE) -> np.ndarray:
    half = np.asarray(size, float) / 2
    return np.array([X.multiply(half * np.array(s)) for s in itertools.product((-1, 1), repeat=3)])


def block_hull(ground_truth: GroundTruth, X: RigidTransform) -> np.ndarray:
    """The block's projected outline: the convex hull (k, 2) of its corners in (u, v) pixels."""
    uv = ground_truth.project(block_corners(X, ground_truth.config.scene.block_size))[:, :2].astype(np.float32)
    return cv2.convexHull(uv)[:, 0, :]


def block_silhouette(ground_truth: GroundTruth, X: RigidTransform) -> np.ndarray:
    """Boolean (H, W) mask of the pixels the unoccluded block may touch (its hull, boundary included)."""
    mask = np.zeros((ground_truth.height, ground_truth.width), np.uint8)
    cv2.fillConvexPoly(mask, np.round(block_hull(ground_truth, X)).astype(np.int32), 1)
    return mask.astype(bool)


def sample_block_placements(rng: np.random.Generator, ground_truth: GroundTruth, colors: list[str],
                            scene: SceneSettings, margin: float = 0.05, min_separation: float = 0.10,
                            image_margin_px: float = 2.0, max_tries: int = 2000) -> dict[str, RigidTransform]:
    """Upright blocks, one per colour, fully in view and apart on the table and in the image."""
    lo = np.asarray(scene.table_xy) - TABLE_HALF + margin
    hi = np.asarray(scene.table_xy) + TABLE_HALF - margin
    for _ in range(max_tries):
        poses, silhouettes = {}, []
        for color in colors:
            for _ in range(200):
                x, y = rng.uniform(lo, hi)
                X = block_pose_on_table(scene, x, y, rng.uniform(-np.pi, np.pi))
                if not np.all(ground_truth.in_view(ground_truth.project(block_corners(X, scene.block_size)), image_margin_px)):
                    continue
                if any(np.linalg.norm(X.translation()[:2] - P.translation()[:2]) < min_separation
                       for P in poses.values()):
                    continue
                silhouette = cv2.dilate(block_silhouette(ground_truth, X).astype(np.uint8), np.ones((3, 3))) > 0
                if any(np.any(silhouette & s) for s in silhouettes):
                    continue
                poses[color] = X
                silhouettes.append(silhouette)
                break
        if len(poses) == len(colors):
            return poses
    raise RuntimeError(f"could not place {len(colors)} blocks apart and in view in {max_tries} tries")


def visible_fractions(world, context, ground_truth: GroundTruth) -> dict[str, float]:
    """Each block's visible pixels in the rendered label image, over its unoccluded outline's area."""
    labels = world.port("label_image").Eval(context).data[:, :, 0]
    poses = world.block_poses(context)
    fractions = {}
    for color, instance in world.models.blocks.items():
        label = visual_label(world, world.plant.GetBodyByName(f"{color}_block", instance))
        expected = cv2.contourArea(block_hull(ground_truth, poses[color]))  # pixels whose centre it covers
        fractions[color] = float(np.sum(labels == label) / max(expected, 1.0))
    return fractions


def sample_unoccluded_placements(world, ground_truth: GroundTruth, rng: np.random.Generator,
                                 colors: list[str] | None = None, min_visible: float = 0.9,
                                 max_tries: int = 200, **kwargs) -> dict[str, RigidTransform]:
    """As `sample_block_placements`, and also unoccluded by the arm at home in the rendered image."""
    colors = list(world.models.blocks) if colors is None else colors
    context = world.create_context()
    for _ in range(max_tries):
        poses = sample_block_placements(rng, ground_truth, colors, world.config.scene, **kwargs)
        world.set_block_poses(context, poses)
        if all(f >= min_visible for f in visible_fractions(world, context, ground_truth).values()):
            return poses
    raise RuntimeError(f"no unoccluded placement of {colors} found in {max_tries} tries")
