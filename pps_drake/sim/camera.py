"""The fixed RGB-D camera's geometry: its pose from a look-at, Drake's CameraConfig, its intrinsics.

Shared by the world (which renders through it) and the ground truth (which projects through it).
"""
import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.sensors import CameraConfig

from pps_drake.config import CameraSettings
from pps_drake.errors import ConfigError

RENDERER = "vtk"


def camera_pose(settings: CameraSettings) -> RigidTransform:
    """X_WC of a camera at `position` looking at `look_at` (Drake's camera frame: +z forward, +y down)."""
    position, target = np.asarray(settings.position, float), np.asarray(settings.look_at, float)
    z = target - position
    if np.linalg.norm(z) < 1e-6:
        raise ConfigError("camera.look_at must differ from camera.position")
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:
        raise ConfigError("camera must not look straight up or down (its image's 'up' would be undefined)")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), position)


def camera_config(settings: CameraSettings) -> CameraConfig:
    """Drake's CameraConfig for the settings: colour, depth (metres) and label images."""
    config = CameraConfig(width=settings.width, height=settings.height, renderer_name=RENDERER,
                          clipping_near=0.05, clipping_far=20.0, z_near=settings.z_near, z_far=settings.z_far,
                          rgb=True, depth=True, label=True, name="camera")
    config.focal = CameraConfig.FovDegrees(y=settings.fov_y_degrees)
    config.X_PB = Transform(camera_pose(settings))
    return config


def camera_intrinsics(settings: CameraSettings) -> tuple[float, float, float, float]:
    """(fx, fy, cx, cy) in pixels, as Drake's renderer uses them (pixel centres at integer indices)."""
    color_camera, _ = camera_config(settings).MakeCameras()
    k = color_camera.core().intrinsics()
    return k.focal_x(), k.focal_y(), k.center_x(), k.center_y()
