"""The agent's perception: colour and depth images in; masks, depth ranges, centres and vectors out.

From images only (never the label image, never ground truth). Paper section 4.1.1 and Fig. 2:

- The agent learns which colours are its own "self" from motion: while it babbles, the colours of the
  pixels that change from one node's frame to the next are the self, and the colours that stay put are
  the static background (`SelfColorModel`, learned from the first frames of babbling).
- The palm mask p: the self pixels of the yellow marker held between the fingers.
- The hand mask h: the palm plus the self pixels near it (the fingers and the lower wrist), within a
  radius proportional to the palm's apparent size.
- Depth range D(m) = [min, max] of the depth image over a mask; centre c = (u, v, d): the mask's centre
  of mass and its mean depth (metres); the gripper vector from c^h through c^p.
- The finger line: the direction in which the fingers open and close, from the self pixels flanking the
  palm (Exp 13, beyond the paper; `finger_line`).
- Objects (blocks): pixels of colours that the background never showed, which are not self; one mask per
  colour cluster, with its depth range, centre, major axis and the spread of its pixels in (u, v, d). Its
  whole silhouette (Exp 13, beyond the paper; `silhouette`) adds the faces in shade, which have no hue to
  match but stand off the background in depth. The silhouette's top face (its pixels nearest in depth)
  gives the block's yaw in the image (`top_face_angle`).
"""
from dataclasses import dataclass, field

import cv2
import numpy as np

from pps_drake.config import PerceptionSettings

H_BINS, S_BINS, V_BINS = 30, 8, 4
HIST_SHAPE = (H_BINS, S_BINS, V_BINS)
NAN3 = np.full(3, np.nan)


def to_hsv(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)


def color_bins(hsv: np.ndarray) -> np.ndarray:
    """Flat histogram-bin index of every pixel (H, W) for the (hue, saturation, value) histogram."""
    h = hsv[..., 0].astype(np.int32) * H_BINS // 180
    s = hsv[..., 1].astype(np.int32) * S_BINS // 256
    v = hsv[..., 2].astype(np.int32) * V_BINS // 256
    return (h * S_BINS + s) * V_BINS + v


@dataclass
class SelfColorModel:
    """Per colour bin: how often pixels of that colour moved (self) or stayed (background) in babbling."""
    moved: np.ndarray  # (bins,) counts
    stayed: np.ndarray  # (bins,) counts
    self_ratio: float

    @classmethod
    def learn(cls, frames: list[np.ndarray], settings: PerceptionSettings) -> "SelfColorModel":
        """From consecutive babbling frames (RGB): colours of changed vs unchanged pixels."""
        bins = H_BINS * S_BINS * V_BINS
        moved, stayed = np.zeros(bins), np.zeros(bins)
        for before, after in zip(frames[:-1], frames[1:]):
            changed = np.abs(after.astype(np.int16) - before.astype(np.int16)).max(axis=2) > settings.change_threshold
            for frame in (before, after):
                b = color_bins(to_hsv(frame))
                moved += np.bincount(b[changed], minlength=bins)
                stayed += np.bincount(b[~changed], minlength=bins)
        return cls(moved, stayed, settings.self_ratio)

    @property
    def is_self(self) -> np.ndarray:
        total = self.moved + self.stayed
        return (total > 0) & (self.moved >= self.self_ratio * np.maximum(total, 1))

    @property
    def seen_in_background(self) -> np.ndarray:
        return (self.stayed > 0) & ~self.is_self

    def self_mask(self, rgb: np.ndarray) -> np.ndarray:
        return self.is_self[color_bins(to_hsv(rgb))]

    def novel_mask(self, rgb: np.ndarray, min_saturation: int = 0, min_value: int = 0) -> np.ndarray:
        """Pixels of colours neither self nor ever seen in the background (new objects), and at least as
        saturated and bright as given (a near-black pixel's hue is meaningless)."""
        hsv = to_hsv(rgb)
        b = color_bins(hsv)
        return (~self.seen_in_background[b] & ~self.is_self[b] & (hsv[..., 1] >= min_saturation)
                & (hsv[..., 2] >= min_value))

    def to_arrays(self) -> dict:
        return {"self_moved": self.moved, "self_stayed": self.stayed, "self_ratio": np.array(self.self_ratio)}

    @classmethod
    def from_arrays(cls, arrays) -> "SelfColorModel":
        return cls(np.asarray(arrays["self_moved"], float), np.asarray(arrays["self_stayed"], float),
                   float(arrays["self_ratio"]))


# ---- masks and their properties ----------------------------------------------------------------------
def depth_range(mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """[min, max] depth over the mask's pixels with a finite depth; [nan, nan] if none."""
    values = depth[mask]
    values = values[np.isfinite(values)]
    return np.array([values.min(), values.max()]) if values.size else np.array([np.nan, np.nan])


def ranges_meet(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Do depth ranges [min, max] meet? Element-wise over (..., 2) arrays; NaN compares False, so an unseen
    mask's range meets nothing."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return (a[..., 0] <= b[..., 1]) & (a[..., 1] >= b[..., 0])


def center(mask: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(u, v, d): the mask's centre of mass (column, row, pixels) and its mean depth (metres)."""
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    if m["m00"] == 0:
        return NAN3.copy()
    values = depth[mask]
    values = values[np.isfinite(values)]
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"], values.mean() if values.size else np.nan])


def major_axis(mask: np.ndarray) -> np.ndarray:
    """Unit (du, dv) along the mask's major axis (from its second central moments); nan if empty."""
    m = cv2.moments(mask.astype(np.uint8), binaryImage=True)
    if m["m00"] == 0:
        return np.full(2, np.nan)
    angle = 0.5 * np.arctan2(2 * m["mu11"], m["mu20"] - m["mu02"])
    return np.array([np.cos(angle), np.sin(angle)])


def top_face_angle(mask: np.ndarray, depth: np.ndarray, depth_tolerance: float) -> float:
    """The direction of the edges of the object's top face in the image, in degrees within [0, 90) (a
    square face's edges repeat every 90): OpenCV's minimum-area rectangle about the mask's pixels within
    `depth_tolerance` (m) of its nearest depth. The camera looks down on the table, so those are its top
    face (an upright block's end, a fallen block's side). Exp 13, beyond the paper: the block's yaw, which
    its major axis (upright, along the line of sight) does not give. nan with under 3 such pixels."""
    values = np.where(mask, depth, np.nan)
    if not np.isfinite(values).any():
        return float("nan")
    with np.errstate(invalid="ignore"):
        v, u = np.nonzero(values <= np.nanmin(values) + depth_tolerance)
    if len(u) < 3:
        return float("nan")
    _, _, angle = cv2.minAreaRect(np.column_stack([u, v]).astype(np.float32))
    return float(angle % 90.0)


def iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks (eq. 10); 1.0 when both are empty."""
    union = np.count_nonzero(a | b)
    return 1.0 if union == 0 else np.count_nonzero(a & b) / union


def largest_component(mask: np.ndarray) -> np.ndarray:
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return np.zeros_like(mask, bool)
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


def convex_hull_mask(mask: np.ndarray) -> np.ndarray:
    """The convex hull of a mask's pixels, as a mask (used for the swept-edge mask s_ij)."""
    points = cv2.findNonZero(mask.astype(np.uint8))
    out = np.zeros(mask.shape, np.uint8)
    if points is not None:
        cv2.fillConvexPoly(out, cv2.convexHull(points), 1)
    return out.astype(bool)


def swept_area(mask_a: np.ndarray, range_a: np.ndarray, mask_b: np.ndarray,
               range_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The area swept moving between two hand percepts (mask, depth range): the convex hull of both masks,
    and the depth range [min of both minima, max of both maxima]; NaN if the hand was seen at neither end
    (s_ij, section 4.1.1)."""
    mask = convex_hull_mask(np.asarray(mask_a, bool) | np.asarray(mask_b, bool))
    ranges = np.vstack([range_a, range_b]).astype(float)
    if np.isnan(ranges).all():
        return mask, np.array([np.nan, np.nan])
    return mask, np.array([np.nanmin(ranges[:, 0]), np.nanmax(ranges[:, 1])])


# ---- the hand ----------------------------------------------------------------------------------------
@dataclass
class HandPercept:
    palm_mask: np.ndarray  # (H, W) bool
    hand_mask: np.ndarray
    palm_depth_range: np.ndarray  # (2,)
    hand_depth_range: np.ndarray
    palm_center: np.ndarray  # (3,) u, v, d
    hand_center: np.ndarray

    @property
    def gripper_vector(self) -> np.ndarray:
        """From the hand centre through the palm centre (paper Fig. 2(c))."""
        return self.palm_center - self.hand_center

    @property
    def palm_seen(self) -> bool:
        return bool(np.isfinite(self.palm_center).all())


def palm_color_mask(hsv: np.ndarray, settings: PerceptionSettings) -> np.ndarray:
    lo = np.array([settings.palm_hue[0], settings.palm_min_saturation, settings.palm_min_value], np.uint8)
    hi = np.array([settings.palm_hue[1], 255, 255], np.uint8)
    return cv2.inRange(hsv, lo, hi) > 0


def perceive_hand(rgb: np.ndarray, depth: np.ndarray, model: SelfColorModel,
                  settings: PerceptionSettings) -> HandPercept:
    """The palm and hand masks of one frame, with their depth ranges and centres."""
    hsv = to_hsv(rgb)
    self_mask = model.is_self[color_bins(hsv)]
    palm = largest_component(self_mask & palm_color_mask(hsv, settings))
    area = int(np.count_nonzero(palm))
    if area < settings.min_palm_pixels:
        empty = np.zeros_like(palm)
        return HandPercept(empty, empty, np.full(2, np.nan), np.full(2, np.nan), NAN3.copy(), NAN3.copy())
    radius = max(1, int(round(settings.hand_radius_factor * np.sqrt(area / np.pi))))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    near = cv2.dilate(palm.astype(np.uint8), kernel) > 0
    hand = palm | (self_mask & near)
    return HandPercept(palm, hand, depth_range(palm, depth), depth_range(hand, depth), center(palm, depth),
                       center(hand, depth))


def pixel_points(mask: np.ndarray, depth: np.ndarray, depth_scale: float = 1.0) -> np.ndarray:
    """(N, 3): each mask pixel with a finite depth as (u, v, d * depth_scale)."""
    v, u = np.nonzero(mask)
    d = depth[v, u]
    seen = np.isfinite(d)
    return np.column_stack([u[seen], v[seen], d[seen] * depth_scale]).astype(float)


def finger_line(hand: HandPercept, depth: np.ndarray, depth_scale: float, share: float = 0.25) -> np.ndarray:
    """The line along which the fingers open and close, as a unit (u, v, d * depth_scale) vector (sign
    arbitrary; nan if the palm is unseen). The pads flank the palm marker, so the hand's own pixels nearest
    the palm centre in (u, v, scaled d), as many as `share` of the palm's (at least 3), spread about it
    along that line. (Exp 13, beyond the paper: the paper's agent had no percept of the gripper plane,
    section 5.4.1.)"""
    if not hand.palm_seen:
        return NAN3.copy()
    points = pixel_points(hand.hand_mask & ~hand.palm_mask, depth, depth_scale)
    if len(points) < 3:
        return NAN3.copy()
    # about the palm centre, not the pads' mean: the pads lie either side of it
    x = points - hand.palm_center * [1.0, 1.0, depth_scale]
    count = max(3, int(share * np.count_nonzero(hand.palm_mask)))
    nearest = x[np.argsort(np.linalg.norm(x, axis=1))[:count]]
    return np.linalg.eigh(nearest.T @ nearest)[1][:, -1]


# ---- objects -----------------------------------------------------------------------------------------
@dataclass
class ObjectPercept:
    mask: np.ndarray
    depth_range: np.ndarray
    center: np.ndarray  # (u, v, d)
    axis: np.ndarray  # (du, dv) unit major axis
    hue: float  # mean OpenCV hue, to recognise the object again
    # covariance of (u, v, d) over the mask's largest component, depth in metres
    spread: np.ndarray = field(default_factory=lambda: np.full((3, 3), np.nan))
    # the percept of its whole silhouette (`silhouette`): the object as far as depth shows it
    body: "ObjectPercept | None" = None
    face_angle: float = float("nan")  # its top face's edges in the image (`top_face_angle`), degrees

    def major_axis_3d(self, depth_scale: float) -> np.ndarray:
        """The major axis o in (u, v, d * depth_scale), from the pixels' spread (nan if unknown)."""
        scale = np.diag([1.0, 1.0, depth_scale])
        spread = scale @ self.spread @ scale
        if not np.isfinite(spread).all():
            return NAN3.copy()
        return np.linalg.eigh(spread)[1][:, -1]


def silhouette(mask: np.ndarray, depth: np.ndarray, background_depth: np.ndarray, margin_px: int,
               stand_off_m: float) -> np.ndarray:
    """The object's whole silhouette: its mask's largest component grown, within `margin_px`, over the
    connected pixels that stand at least `stand_off_m` nearer than `background_depth` (the agent's own view
    of the empty scene from the same place). Its faces in shade are dark, with no hue to match and the
    colours of the agent's own dark body, so the colour mask holds only its lit faces, whose centre lies off
    the object's own by up to a block's width; in depth the shaded faces stand off as the lit ones do, and
    the agent's own body, where it was, does not. Returns the mask with the grown pixels added."""
    core = largest_component(mask)
    if not core.any():
        return mask.copy()
    within = cv2.dilate(core.astype(np.uint8), np.ones((2 * margin_px + 1,) * 2, np.uint8)).astype(bool)
    with np.errstate(invalid="ignore"):
        standing = (depth < np.asarray(background_depth, float) - stand_off_m) & within | core
    _, labels = cv2.connectedComponents(standing.astype(np.uint8), connectivity=8)
    return mask | np.isin(labels, np.unique(labels[core]))


def object_percept(mask: np.ndarray, depth: np.ndarray, hue: float, settings: PerceptionSettings,
                   background_depth: np.ndarray | None = None) -> ObjectPercept:
    """An object's percept from its colour mask; with `background_depth`, the percept of its whole
    silhouette as its `body`."""
    points = pixel_points(largest_component(mask), depth)  # stray pixels of the hue would swamp the spread
    spread = np.cov(points.T) if len(points) >= 3 else np.full((3, 3), np.nan)
    percept = ObjectPercept(mask, depth_range(mask, depth), center(mask, depth), major_axis(mask), hue, spread,
                            face_angle=top_face_angle(mask, depth, settings.top_face_depth_m))
    if background_depth is not None:
        whole = silhouette(mask, depth, background_depth, settings.silhouette_margin_px, settings.silhouette_stand_off_m)
        percept.body = object_percept(whole, depth, hue, settings)
    return percept


def perceive_objects(rgb: np.ndarray, depth: np.ndarray, model: SelfColorModel, settings: PerceptionSettings,
                     background_depth: np.ndarray | None = None) -> list[ObjectPercept]:
    """Objects of novel colours: one per hue cluster of the novel, non-self pixels, largest first. With
    `background_depth` (the empty scene's depth from the same view), each with its whole silhouette."""
    hsv = to_hsv(rgb)
    novel = model.novel_mask(rgb, settings.object_min_saturation, settings.object_min_value)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(novel.astype(np.uint8), connectivity=8)
    found = []
    for k in range(1, n):
        if stats[k, cv2.CC_STAT_AREA] < settings.min_object_pixels:
            continue
        component = labels == k
        found.append((float(np.median(hsv[..., 0][component])), component))
    # Components of one hue (a block split by an occluder) are one object.
    found.sort(key=lambda x: x[0])
    groups: list[tuple[float, np.ndarray]] = []
    for hue, component in found:
        if groups and hue_distance(groups[-1][0], hue) <= 6:
            groups[-1] = (groups[-1][0], groups[-1][1] | component)
        else:
            groups.append((hue, component))
    # Each object's mask is its hue's mask, as it will be tracked (`object_mask_by_hue`), so that an
    # unchanged object keeps IOU 1 with itself.
    objects = [object_percept(object_mask_by_hue(rgb, model, h, settings), depth, h, settings, background_depth)
               for h, _ in groups]
    return sorted(objects, key=lambda o: -np.count_nonzero(o.mask))


def hue_distance(a: float, b: float) -> float:
    """Distance on OpenCV's 180-step hue circle."""
    d = abs(a - b) % 180
    return min(d, 180 - d)


def object_mask_by_hue(rgb: np.ndarray, model: SelfColorModel, hue: float, settings: PerceptionSettings) -> np.ndarray:
    """The novel, non-self, coloured pixels near a known object's hue (to find it again)."""
    hsv = to_hsv(rgb)
    offset = np.abs(hsv[..., 0].astype(float) - hue) % 180
    close = np.minimum(offset, 180 - offset) <= settings.object_hue_tolerance
    return model.novel_mask(rgb, settings.object_min_saturation, settings.object_min_value) & close


def own_hand_absent(rgb: np.ndarray, model: SelfColorModel) -> np.ndarray:
    """The pixels the agent's own body does not cover in this image, its self pixels grown by one pixel
    (their blurred rims are of neither colour)."""
    hand = cv2.dilate(model.self_mask(rgb).astype(np.uint8), np.ones((3, 3), np.uint8))
    return hand == 0


def apparent_change(initial: np.ndarray, current: np.ndarray, threshold: float, visible: np.ndarray | None = None,
                    min_pixels: int = 0) -> bool:
    """Is an object's mask now unlike its initial one (IOU, eq. 10, under `threshold`)? With `visible`, only
    those pixels count (where the agent's own hand is absent), and fewer than `min_pixels` of the initial
    mask left visible is no evidence of a change."""
    if visible is None:
        return iou(initial, current) < threshold
    if np.count_nonzero(initial & visible) < min_pixels:
        return False
    return iou(initial & visible, current & visible) < threshold


# ---- packed storage ----------------------------------------------------------------------------------
def pack_masks(masks: np.ndarray) -> np.ndarray:
    """(N, H, W) bool -> (N, ceil(H*W/8)) uint8: 2400 bytes a 160x120 mask."""
    masks = np.asarray(masks, bool)
    return np.packbits(masks.reshape(masks.shape[0], -1), axis=1)


def unpack_masks(packed: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    packed = np.atleast_2d(packed)
    n = shape[0] * shape[1]
    return np.unpackbits(packed, axis=1, count=n).reshape(packed.shape[0], *shape).astype(bool)
