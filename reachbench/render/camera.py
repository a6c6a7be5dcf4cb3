"""What both simulators' pictures share: the view, in MuJoCo's free-camera terms, and the goal marker."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    """A camera at `distance` from `lookat`, `azimuth` degrees around z from +x and
    `elevation` degrees above the horizontal (negative: looking down), as MuJoCo's
    `MjvCamera`; `fovy` is the vertical field of view in degrees."""

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float
    fovy: float = 45.0

    def eye(self) -> np.ndarray:
        """The camera position MuJoCo derives from these angles (for PyBullet's view matrix)."""
        azimuth, elevation = np.radians(self.azimuth), np.radians(self.elevation)
        forward = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
        return np.asarray(self.lookat) - self.distance * forward


# Looks at the box of FetchReach's goals (+-0.15 m around the initial grip at about
# (1.34, 0.75, 0.53)) from the robot's right, a little from above and ahead: the gripper
# and the goal marker stand apart (a view from the table's far side hid the goal behind
# the gripper at the start).
DEFAULT_CAMERA = Camera(lookat=(1.3, 0.75, 0.55), distance=1.2, azimuth=105.0, elevation=-25.0)

# The goal is drawn as upstream's target marker, a red ball (FetchReach's site `target0`),
# but 3 cm in radius instead of 2 so that it still covers a few pixels in a thumbnail.
GOAL_MARKER_RADIUS = 0.03
