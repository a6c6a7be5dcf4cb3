"""Replaying a recorded grip trajectory in MuJoCo's FetchReach and rendering it offscreen.

Needs an OpenGL backend chosen before `mujoco` is first imported (MUJOCO_GL=egl or
osmesa): `reachbench.render.render_run` runs this in a process of its own that sets it.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from reachbench.envs import EnvSpec, make_env
from reachbench.render.camera import GOAL_MARKER_RADIUS, Camera

# The grip follows the mocap body through a soft weld; a replayed position counts as
# reached within this distance, or after this many 2 ms physics steps.
SETTLE_TOLERANCE = 1e-3
MAX_SETTLE_STEPS = 250


class MujocoReplay:
    """FetchReach-v4 posed kinematically at recorded grip positions: the mocap target the
    gripper is welded to is put on each position and the physics settles the arm there.
    The goal is upstream's own target marker (site `target0`, a red ball), enlarged."""

    def __init__(self, spec: EnvSpec, width: int, height: int, camera: Camera) -> None:
        self._env = make_env(spec)
        self._env.reset(seed=0)
        self._base: Any = self._env.unwrapped
        model = self._base.model
        self._model, self._data = model, self._base.data
        self._mocap = int(model.body_mocapid[model.body("robot0:mocap").id])
        self._grip_site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "robot0:grip")
        model.site_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "target0")] = GOAL_MARKER_RADIUS
        # The offscreen buffer must hold the image (FetchReach's model asks for 480 x 480).
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.lookat[:] = camera.lookat
        self._camera.distance = camera.distance
        self._camera.azimuth = camera.azimuth
        self._camera.elevation = camera.elevation
        model.vis.global_.fovy = camera.fovy

    def frame(self, grip: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """An RGB image (height x width x 3, uint8) of the arm with its grip at `grip` and
        the target marker at `goal`."""
        self._base.goal = np.asarray(goal, dtype=np.float64)
        self._base._render_callback()  # upstream's own code moving `target0` to the goal
        # The weld holds the gripper body, not the grip site, at the mocap: put the mocap
        # where the body is, keeping its orientation, then shift it by the grip's error.
        self._base._utils.reset_mocap2body_xpos(self._model, self._data)
        self._data.mocap_pos[self._mocap] += np.asarray(grip) - self._data.site_xpos[self._grip_site]
        for _ in range(MAX_SETTLE_STEPS):
            mujoco.mj_step(self._model, self._data)
            if np.linalg.norm(self._data.site_xpos[self._grip_site] - grip) < SETTLE_TOLERANCE:
                break
        self._renderer.update_scene(self._data, camera=self._camera)
        return self._renderer.render().copy()

    def grip(self) -> np.ndarray:
        return self._data.site_xpos[self._grip_site].copy()

    def close(self) -> None:
        self._renderer.close()
        self._env.close()
