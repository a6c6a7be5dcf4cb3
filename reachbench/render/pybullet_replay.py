"""Replaying a recorded grip trajectory in the PyBullet port, rendered by TinyRenderer
(PyBullet's CPU rasteriser: no OpenGL needed)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pybullet

from reachbench.envs import EnvSpec, make_env
from reachbench.render.camera import GOAL_MARKER_RADIUS, Camera

GOAL_COLOR = (1.0, 0.0, 0.0, 1.0)  # as FetchReach's target0
# IK from the previous posture, repeated as the env does when it poses the arm: the
# first pass from a far posture can leave millimetres.
IK_PASSES = 3
NEAR, FAR = 0.05, 10.0


class BulletReplay:
    """The PyBullet port posed kinematically at recorded grip positions with the env's own
    inverse kinematics (gripper pointing down); the goal is a visual-only red ball, so it
    never collides with the arm."""

    def __init__(self, spec: EnvSpec, width: int, height: int, camera: Camera) -> None:
        self._env = make_env(spec)
        self._env.reset(seed=0)
        self._base: Any = self._env.unwrapped
        client = self._base._client
        self._client = client
        marker = client.createVisualShape(pybullet.GEOM_SPHERE, radius=GOAL_MARKER_RADIUS, rgbaColor=GOAL_COLOR)
        self._marker = client.createMultiBody(baseMass=0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=marker)
        self._width, self._height = width, height
        self._view = client.computeViewMatrix(camera.eye().tolist(), list(camera.lookat), [0.0, 0.0, 1.0])
        self._projection = client.computeProjectionMatrixFOV(fov=camera.fovy, aspect=width / height, nearVal=NEAR, farVal=FAR)

    def frame(self, grip: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """An RGB image (height x width x 3, uint8) of the arm with its grip at `grip` and
        the goal marker at `goal`."""
        self._client.resetBasePositionAndOrientation(self._marker, np.asarray(goal, dtype=float).tolist(), (0, 0, 0, 1))
        for _ in range(IK_PASSES):
            positions = self._base._solve_ik(np.asarray(grip, dtype=np.float64))
            self._base._set_joints(positions, np.zeros_like(positions))
        _, _, rgba, _, _ = self._client.getCameraImage(
            self._width, self._height, self._view, self._projection, renderer=pybullet.ER_TINY_RENDERER
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(self._height, self._width, 4)[..., :3].copy()

    def grip(self) -> np.ndarray:
        return self._base._grip_position()

    def close(self) -> None:
        self._env.close()
