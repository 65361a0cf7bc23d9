"""The agent's perception, checked against the renderer's label image (which the agent never sees)."""
import cv2
import numpy as np
import pytest
from conftest import handpicked, random_valid_configurations

from pps_drake.agent.perception import (
    SelfColorModel,
    apparent_change,
    finger_line,
    iou,
    major_axis,
    object_mask_by_hue,
    own_hand_absent,
    pack_masks,
    perceive_hand,
    perceive_objects,
    silhouette,
    top_face_angle,
    unpack_masks,
)
from pps_drake.config import PerceptionSettings, SceneSettings, WorldConfig
from pps_drake.experiments.placement import sample_unoccluded_placements
from pps_drake.sim.camera import camera_intrinsics
from pps_drake.sim.ground_truth import GroundTruth
from pps_drake.sim.labels import visual_label, visual_labels
from pps_drake.sim.world import build_world


def body_labels(world, instance, skip=("torso", "pedestal", "base")):
    return {label for b in world.plant.GetBodyIndices(instance) if world.plant.get_body(b).name() not in skip
            for label in visual_labels(world, world.plant.get_body(b))}


@pytest.fixture(scope="module")
def frames(kinematic_world, truth):
    world = kinematic_world
    context = world.create_context()
    out = []
    for q in random_valid_configurations(truth, 80, seed=21):
        world.place(context, q)
        out.append((q, np.array(world.port("color_image").Eval(context).data[:, :, :3]),
                    np.array(world.port("depth_image").Eval(context).data[:, :, 0]),
                    np.array(world.port("label_image").Eval(context).data[:, :, 0])))
    return out


@pytest.fixture(scope="module")
def model(frames):
    return SelfColorModel.learn([f[1] for f in frames[:40]], PerceptionSettings())


def test_self_segmentation_learned_from_motion_matches_the_robots_pixels(kinematic_world, frames, model):
    robot = body_labels(kinematic_world, kinematic_world.models.robot) | body_labels(kinematic_world,
                                                                                      kinematic_world.models.marker)
    scores = [iou(model.self_mask(rgb), np.isin(labels, list(robot))) for _, rgb, _, labels in frames[40:]]
    assert np.median(scores) > 0.95


def test_palm_mask_and_centre_match_the_marker(kinematic_world, truth, frames, model):
    marker = visual_label(kinematic_world, kinematic_world.plant.GetBodyByName("palm_marker"))
    scores, errors = [], []
    for q, rgb, depth, labels in frames:
        hand = perceive_hand(rgb, depth, model, PerceptionSettings())
        truth_mask = labels == marker
        if truth_mask.sum() >= 10:
            scores.append(iou(hand.palm_mask, truth_mask))
        if hand.palm_seen:
            errors.append(np.hypot(*(hand.palm_center[:2] - truth.palm_uv_depth(q)[:2])))
            assert np.all(hand.hand_mask[hand.palm_mask])  # the hand includes the palm
            assert hand.hand_mask.sum() > hand.palm_mask.sum()  # ... and the fingers near it
            assert hand.palm_depth_range[0] <= hand.palm_center[2] <= hand.palm_depth_range[1]
    assert np.median(scores) > 0.85
    assert np.median(errors) < 2.0


def projected(truth, point, direction, scale):
    """A world direction at a point, as the unit (u, v, d * scale) direction the camera sees it in."""
    ends = truth.project(np.array([point, point + 0.01 * np.asarray(direction)])) * [1.0, 1.0, scale]
    return (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])


def angle_between_lines(a, b):
    return np.degrees(np.arccos(np.clip(abs(np.dot(a, b)), 0.0, 1.0)))


def test_the_finger_line_runs_between_the_fingers(kinematic_world, truth, frames, model):
    scale = camera_intrinsics(kinematic_world.config.camera)[0] / np.median([truth.palm_uv_depth(f[0])[2] for f in frames])
    errors, unseen = [], 0
    for q, rgb, depth, _ in frames:
        hand = perceive_hand(rgb, depth, model, PerceptionSettings())
        line = finger_line(hand, depth, scale)
        if not hand.palm_seen:
            assert np.isnan(line).all()
            continue
        unseen += not np.isfinite(line).all()
        palm = truth.palm_point(q)
        fingers = truth.gripper_base_frame.CalcPoseInWorld(truth._context).rotation().matrix()[:, 1]
        errors.append(angle_between_lines(line, projected(truth, palm, fingers, scale)))
    assert unseen == 0 and len(errors) > 40
    assert np.median(errors) < 12.0 and np.percentile(errors, 75) < 25.0


def test_blocks_are_found_by_their_novel_colours(truth, model):
    config = handpicked(scene=SceneSettings(blocks=["red", "green", "blue"]))
    world = build_world(config)
    poses = sample_unoccluded_placements(world, GroundTruth(config), np.random.default_rng(3))
    context = world.create_context(block_poses=poses)
    rgb = np.array(world.port("color_image").Eval(context).data[:, :, :3])
    depth = np.array(world.port("depth_image").Eval(context).data[:, :, 0])
    labels = np.array(world.port("label_image").Eval(context).data[:, :, 0])
    objects = perceive_objects(rgb, depth, model, PerceptionSettings())
    assert len(objects) == 3
    for color in ("red", "green", "blue"):
        truth_mask = labels == visual_label(world, world.plant.GetBodyByName(f"{color}_block"))
        best = max(objects, key=lambda o: iou(o.mask, truth_mask))
        assert iou(best.mask, truth_mask) > 0.8
        assert np.all(np.isfinite(best.center)) and best.depth_range[0] <= best.center[2] <= best.depth_range[1]
        # the upright block's 3-d major axis is the vertical the camera sees there
        scale = camera_intrinsics(config.camera)[0] / best.center[2]
        up = projected(truth, poses[color].translation(), [0.0, 0.0, 1.0], scale)
        assert angle_between_lines(best.major_axis_3d(scale), up) < 15.0


def test_a_blocks_silhouette_holds_its_shaded_faces_and_centres_on_it(model):
    """The colour mask holds only a block's lit faces; its silhouette in depth against the empty scene
    (Exp 13) adds the faces in shade, so it matches the block's rendered label mask better, its centre lies
    nearer the projection of the block's own centre, and its major axis is the upright block's vertical
    where the camera sees a side. In the default world, whose camera sees the blocks' shaded sides."""
    world = build_world(WorldConfig(scene=SceneSettings(blocks=["red"])))
    truth = GroundTruth(WorldConfig())
    empty = build_world(WorldConfig(scene=SceneSettings(blocks=[])))
    background = np.array(empty.port("depth_image").Eval(empty.create_context()).data[:, :, 0])
    label = visual_label(world, world.plant.GetBodyByName("red_block"))
    colour_iou, body_iou, colour_error, body_error, colour_axis, body_axis = [], [], [], [], [], []
    for seed in range(24):
        poses = sample_unoccluded_placements(world, truth, np.random.default_rng(100 + seed))
        context = world.create_context(block_poses=poses)
        rgb = np.array(world.port("color_image").Eval(context).data[:, :, :3])
        depth = np.array(world.port("depth_image").Eval(context).data[:, :, 0])
        labels = np.array(world.port("label_image").Eval(context).data[:, :, 0])
        target = perceive_objects(rgb, depth, model, PerceptionSettings(), background)[0]
        colour_iou.append(iou(target.mask, labels == label))
        body_iou.append(iou(target.body.mask, labels == label))
        centre = truth.project(poses["red"].translation()[None])[0, :2]
        colour_error.append(np.linalg.norm(target.center[:2] - centre))
        body_error.append(np.linalg.norm(target.body.center[:2] - centre))
        assert target.body.depth_range[0] <= target.body.center[2] <= target.body.depth_range[1]
        scale = camera_intrinsics(world.config.camera)[0] / target.body.center[2]
        up = projected(truth, poses["red"].translation(), [0.0, 0.0, 1.0], scale)
        colour_axis.append(angle_between_lines(target.major_axis_3d(scale), up))
        body_axis.append(angle_between_lines(target.body.major_axis_3d(scale), up))
    assert min(body_iou) > 0.9 and np.mean(body_iou) > np.mean(colour_iou) + 0.05
    # where the colour mask is whole the two agree; where it lacks a face the silhouette is far nearer
    assert np.mean(body_error) < 0.8 * np.mean(colour_error) and max(body_error) < 0.5 * max(colour_error)
    # seen from straight above, only the top face shows and no percept gives the vertical
    assert np.mean(np.array(body_axis) < 12.0) >= 0.8 and np.mean(body_axis) < np.mean(colour_axis)
    assert perceive_objects(rgb, depth, model, PerceptionSettings())[0].body is None  # no background known


def test_a_blocks_top_face_gives_its_yaw(model):
    """The silhouette's pixels nearest in depth are the upright block's top face: the edges of OpenCV's
    minimum-area rectangle about them run, modulo 90 degrees, where the camera sees the block's own edges
    (its x axis at its top, projected: Drake's pose is the truth)."""
    world = build_world(WorldConfig(scene=SceneSettings(blocks=["red"])))
    truth = GroundTruth(WorldConfig())
    empty = build_world(WorldConfig(scene=SceneSettings(blocks=[])))
    background = np.array(empty.port("depth_image").Eval(empty.create_context()).data[:, :, 0])
    errors = []
    for seed in range(24):
        poses = sample_unoccluded_placements(world, truth, np.random.default_rng(200 + seed))
        context = world.create_context(block_poses=poses)
        rgb = np.array(world.port("color_image").Eval(context).data[:, :, :3])
        depth = np.array(world.port("depth_image").Eval(context).data[:, :, 0])
        target = perceive_objects(rgb, depth, model, PerceptionSettings(), background)[0]
        X = poses["red"]
        top, along = truth.project(np.array([X.multiply([0.0, 0.0, 0.055]), X.multiply([0.02, 0.0, 0.055])]))
        edge = np.degrees(np.arctan2(along[1] - top[1], along[0] - top[0]))
        errors.append(abs((target.body.face_angle - edge + 45.0) % 90.0 - 45.0))
        assert 0.0 <= target.body.face_angle < 90.0
    assert np.median(errors) < 5.0 and np.mean(np.array(errors) < 10.0) >= 0.9
    # a square patch turned 30 degrees, nearer than the rim about it; an empty mask has no face
    square = np.zeros((60, 60), np.uint8)
    corners = cv2.boxPoints(((30.0, 30.0), (16.0, 16.0), 30.0)).astype(np.int32)
    cv2.fillConvexPoly(square, corners, 1)
    depth = np.where(square > 0, 0.5, 0.6)
    mask = cv2.dilate(square, np.ones((9, 9), np.uint8)).astype(bool)  # with the lower rim around it
    assert abs(top_face_angle(mask, depth, 0.02) - 30.0) < 3.0
    assert np.isnan(top_face_angle(np.zeros((60, 60), bool), depth, 0.02))


def test_a_silhouette_grows_only_over_what_stands_off_the_background_near_the_mask():
    background = np.fromfunction(lambda v, u: 1.0 + 0.002 * v + 0.001 * u, (60, 80))  # a tilted table
    depth = background.copy()
    depth[20:30, 30:40] -= 0.05  # a box standing on it
    depth[20:30, 55:60] -= 0.05  # another, beyond the margin
    depth[0:10, 30:40] -= 0.05  # something near, but not touching it
    mask = np.zeros(depth.shape, bool)
    mask[20:25, 30:40] = True  # its lit face only
    grown = silhouette(mask, depth, background, margin_px=12, stand_off_m=0.008)
    box = np.zeros_like(mask)
    box[20:30, 30:40] = True
    assert np.array_equal(grown, box)
    assert np.array_equal(silhouette(mask, background, background, 12, 0.008), mask)  # a patch lying flat
    assert not silhouette(np.zeros_like(mask), depth, background, 12, 0.008).any()


def test_the_hand_in_front_of_a_block_is_no_change_of_it_past_the_hand(truth, model):
    """Exp 13 judges an apparent change only where its own hand is absent: the hand passing in front of a
    block hides part of it (the plain IOU falls), but what the hand leaves visible is unchanged."""
    config = handpicked(scene=SceneSettings(blocks=["red"]))
    world = build_world(config)
    poses = sample_unoccluded_placements(world, GroundTruth(config), np.random.default_rng(5))
    context = world.create_context(block_poses=poses)
    block = visual_label(world, world.plant.GetBodyByName("red_block"))
    settings = PerceptionSettings()

    def look():
        return (np.array(world.port("color_image").Eval(context).data[:, :, :3]),
                np.array(world.port("label_image").Eval(context).data[:, :, 0]))
    rgb, _ = look()
    hue = perceive_objects(rgb, np.ones(rgb.shape[:2]), model, settings)[0].hue
    initial = object_mask_by_hue(rgb, model, hue, settings)
    plain, past_hand = [], []
    for q in random_valid_configurations(truth, 150, seed=8):
        world.place(context, q)
        rgb, labels = look()
        hidden = np.count_nonzero(initial & (labels != block)) / np.count_nonzero(initial)
        if not 0.3 <= hidden <= 0.9:  # the hand hides part of the block here
            continue
        current = object_mask_by_hue(rgb, model, hue, settings)
        plain.append(apparent_change(initial, current, 0.8))
        past_hand.append(apparent_change(initial, current, 0.8, own_hand_absent(rgb, model), settings.min_object_pixels))
    assert len(plain) >= 3 and all(plain)
    assert np.mean(past_hand) < 0.2
    # a block that did move is a change past the hand; one the hand hides wholly is no evidence of one
    moved = np.roll(initial, 4, axis=1)
    assert apparent_change(initial, moved, 0.8, np.ones_like(initial), settings.min_object_pixels)
    assert not apparent_change(initial, moved, 0.8, np.zeros_like(initial), settings.min_object_pixels)


def test_iou_and_major_axis():
    a = np.zeros((10, 10), bool)
    a[2:6, 2:4] = True
    b = np.zeros_like(a)
    b[4:8, 2:4] = True
    assert iou(a, b) == pytest.approx(4 / 12)
    assert iou(a, a) == 1.0 and iou(a, np.zeros_like(a)) == 0.0
    assert abs(major_axis(a)[1]) == pytest.approx(1.0)  # the long side runs down the rows (v)


def test_masks_pack_to_2400_bytes_and_back():
    rng = np.random.default_rng(0)
    masks = rng.random((5, 120, 160)) > 0.7
    packed = pack_masks(masks)
    assert packed.shape == (5, 2400) and packed.dtype == np.uint8
    assert np.array_equal(unpack_masks(packed, (120, 160)), masks)
