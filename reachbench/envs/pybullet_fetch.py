"""FetchReach on PyBullet, with the task (goals, reward, success) shared with the MuJoCo env.

The robot is the Fetch arm of gymnasium-robotics' MJCF, converted to a URDF by
`reachbench.envs.fetch_urdf` (same body frames, joint axes, ranges and inertials; the STL
meshes of the installed package as collision shapes). Everything FetchReach-v4 defines is
kept: the 10-D observation (grip position, finger positions, grip velocity times dt,
finger velocities times dt), `achieved_goal` / `desired_goal`, the 4-D action in [-1, 1]
whose first three entries move the gripper by up to 0.05 m, 25 Hz control (20 physics
steps of 2 ms), blocked fingers, the initial arm pose (reached as upstream does, by
pulling the gripper to the same target for 10 steps), no termination on success, and the
`ReachTask` for goals, reward and success.

**Cartesian position control.** MuJoCo's FetchReach welds the gripper to a mocap body:
each step the mocap is put on the gripper plus `0.05 * action` (fixed, downward
orientation) and a soft weld (solref 0.02 s, critically damped) pulls the arm toward it;
within the 40 ms step the grip covers about 65% of the move (0.032 m of 0.05 m). Here the
arm is positioned kinematically: each step PyBullet's inverse kinematics (damped least
squares from the current posture) solves for the grip at the current grip plus
`WELD_RESPONSE * 0.05 * action`, gripper pointing down, and the joints are set there. If
that posture touches the table or the floor, the move is bisected back to its longest
collision-free share, so obstacles stop the gripper as they stop MuJoCo's soft weld.
(A dynamic weld, a PyBullet fixed constraint or PD joint servos tracking the IK, was
tried and rejected: with no joint armature the light Fetch links made it lag unevenly per
joint and diverge from MuJoCo by decimetres within 20 steps.)

**Residual differences** (measured in `tests/test_pybullet.py`):

- The response is kinematic: a constant 65% of the commanded move per step, where
  MuJoCo's second-order weld starts a move at ~61%, carries velocity into the next step
  (a zero action after a full move coasts ~2 mm) and sags ~0.2 mm per step under
  gravity. Same 20 random actions, same start: grip positions 2-3 mm apart on average.
- The observed grip velocity is the step's joint velocity mapped to the grip (close to the
  displacement per step divided by dt); MuJoCo reports the instantaneous velocity at the
  end of the step (about 70% of that).
- The torso lift, head and base joints are fixed (MuJoCo damps them by 1e7-1e11; its torso
  creeps up by about 3.5 cm over 1,000 steps, which changes the arm's posture but not the
  grip, since the grip is welded). Finger joints stay at 0 (upstream's blocked gripper).
- Contacts: only robot-table and robot-floor, with arm meshes as convex hulls, stop the
  gripper; the robot does not collide with itself, whereas MuJoCo lets non-adjacent links
  collide. The arm's convex hulls can touch the table edge earlier than MuJoCo's meshes.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium_robotics.core import GoalEnv


@contextlib.contextmanager
def _c_output_silenced() -> Iterator[None]:
    """PyBullet's C code prints its build time on import and `argv[0]=` on every connect,
    past sys.stdout/sys.stderr; it would interleave with every progress bar, so file
    descriptors 1 and 2 are muted meanwhile."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "wb") as devnull:
            for fd in saved:
                os.dup2(devnull.fileno(), fd)
        yield
    finally:
        # C stdio buffers what it printed; flush it into /dev/null, not into the real output at exit.
        ctypes.CDLL(None).fflush(None)
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)


with _c_output_silenced():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

from reachbench.envs.fetch_urdf import FetchKinematics, write_fetch_urdf  # noqa: E402  (after pybullet's silenced banner)
from reachbench.envs.task import ReachTask  # noqa: E402

SPARSE_ID = "reachbench/FetchReachBullet-v0"
DENSE_ID = "reachbench/FetchReachBulletDense-v0"

TIMESTEP = 0.002
N_SUBSTEPS = 20  # 25 Hz control, as FetchReach-v4
MAX_STEP = 0.05  # metres of gripper motion per unit action
# The gripper's orientation target: upstream's mocap quaternion (1, 0, 1, 0), (w, x, y, z),
# normalised, in PyBullet's (x, y, z, w) order.
GRIPPER_ORIENTATION = (0.0, np.sqrt(0.5), 0.0, np.sqrt(0.5))
# Upstream's initial gripper target, relative to the grip site at the zero arm pose,
# with its gripper_extra_height of 0.2; reached in 10 control steps.
INITIAL_TARGET_OFFSET = np.array([-0.498, 0.005, -0.431 + 0.2])
# Share of the commanded move that MuJoCo's soft weld (solref 0.02 s, critically damped)
# realises within one 40 ms step: 0.032-0.033 m of 0.05 m, measured on FetchReach-v4.
WELD_RESPONSE = 0.65
IK_ITERATIONS = 100
IK_TOLERANCE = 1e-8
COLLISION_BISECTIONS = 6
# FetchReach's table: body table0 at (1.3, 0.75, 0.2), box half-extents (0.25, 0.35, 0.2).
TABLE_POSITION = (1.3, 0.75, 0.2)
TABLE_HALF_EXTENTS = (0.25, 0.35, 0.2)


def _load_robot(client: BulletClient) -> tuple[int, FetchKinematics]:
    # PyBullet reads URDFs from files only; the file is not needed once loaded.
    with tempfile.TemporaryDirectory(prefix="reachbench-fetch-") as tmp:
        path = Path(tmp) / "fetch.urdf"
        kinematics = write_fetch_urdf(path)
        robot = client.loadURDF(
            str(path),
            basePosition=kinematics.base_position.tolist(),
            useFixedBase=True,
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
    return robot, kinematics


class BulletFetchReachEnv(GoalEnv):
    """FetchReach on PyBullet (kinematics, collisions); goals, reward and success from a `ReachTask`.

    :param task: the reaching task (reward type, goal mode, target range, threshold)
    :param render_mode: not supported (headless); must be None
    """

    metadata = {"render_modes": [], "render_fps": 25}

    def __init__(self, task: ReachTask = ReachTask(), render_mode: str | None = None) -> None:  # noqa: B008  (frozen)
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported: the PyBullet port is headless")
        self.task = task
        self.render_mode = render_mode
        self.dt = TIMESTEP * N_SUBSTEPS
        with _c_output_silenced():
            self._client = BulletClient(connection_mode=pybullet.DIRECT)
        self._build_world()
        self.goal = self.initial_gripper_xpos.copy()
        observation = self._get_obs()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = gym.spaces.Dict(
            {key: gym.spaces.Box(-np.inf, np.inf, shape=value.shape, dtype=np.float64) for key, value in observation.items()}
        )

    # Building and resetting the world
    # --------------------------------

    def _build_world(self) -> None:
        client = self._client
        client.setTimeStep(TIMESTEP)
        client.setGravity(0, 0, -9.81)
        client.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        self._floor = client.createMultiBody(0, client.createCollisionShape(pybullet.GEOM_PLANE))
        table = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=TABLE_HALF_EXTENTS)
        self._table = client.createMultiBody(0, table, basePosition=TABLE_POSITION)
        self._robot, self._kinematics = _load_robot(client)
        link_of = {client.getJointInfo(self._robot, i)[12].decode(): i for i in range(client.getNumJoints(self._robot))}
        joint_of = {client.getJointInfo(self._robot, i)[1].decode(): i for i in range(client.getNumJoints(self._robot))}
        self._arm = [joint_of[name] for name in self._kinematics.arm_joints]
        self._fingers = [joint_of[name] for name in self._kinematics.finger_joints]
        self._gripper_link = link_of[self._kinematics.gripper_link]
        self._grip_link = link_of[self._kinematics.grip_link]
        self._joints = self._arm + self._fingers
        self._pose_arm(self._grip_position() + INITIAL_TARGET_OFFSET + self._grip_offset())
        self.initial_gripper_xpos = self._grip_position()
        # Resetting restores this snapshot: no URDF reload, no re-settling.
        self._initial_state = client.saveState()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self._client.restoreState(self._initial_state)
        self.goal = self.task.sample_goal(self.np_random, self.initial_gripper_xpos)
        return self._get_obs(), {}

    # Stepping
    # --------

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if np.shape(action) != self.action_space.shape:
            raise ValueError("Action dimension mismatch")
        action = np.clip(action, self.action_space.low, self.action_space.high)
        # As upstream's mocap: the target is the gripper's current position plus the move.
        self._move_grip(self._grip_position() + WELD_RESPONSE * MAX_STEP * action[:3])
        observation = self._get_obs()
        info = {"is_success": self.task.is_success(observation["achieved_goal"], self.goal)}
        reward = float(self.compute_reward(observation["achieved_goal"], self.goal, info))
        terminated = bool(self.compute_terminated(observation["achieved_goal"], self.goal, info))
        truncated = bool(self.compute_truncated(observation["achieved_goal"], self.goal, info))
        return observation, reward, terminated, truncated, info

    def _solve_ik(self, grip_target: np.ndarray) -> np.ndarray:
        """Joint positions that put the grip at `grip_target` with the gripper pointing
        down, found from the current posture (PyBullet's damped least squares)."""
        # PyBullet's IK targets a link's inertial frame: the massless grip link's is its
        # link frame, the grip site itself.
        solution = self._client.calculateInverseKinematics(
            self._robot,
            self._grip_link,
            np.asarray(grip_target, dtype=np.float64).tolist(),
            GRIPPER_ORIENTATION,
            maxNumIterations=IK_ITERATIONS,
            residualThreshold=IK_TOLERANCE,
        )
        positions = np.array(solution)
        positions[len(self._arm) :] = 0.0  # blocked fingers
        return positions

    def _move_grip(self, grip_target: np.ndarray) -> None:
        """Move the arm kinematically toward `grip_target` as far as the table and the floor allow."""
        start = self._joint_positions()
        goal = self._solve_ik(grip_target)
        fraction, step = 1.0, 0.5
        self._set_joints(goal, (goal - start) / self.dt)
        # Bisect back to the longest collision-free share of the move: the table stops
        # the gripper as it stops MuJoCo's welded gripper.
        if self._touches_table():
            fraction = 0.0
            for _ in range(COLLISION_BISECTIONS):
                trial = fraction + step
                self._set_joints(start + trial * (goal - start), np.zeros_like(goal))
                if not self._touches_table():
                    fraction = trial
                step /= 2
            self._set_joints(start + fraction * (goal - start), fraction * (goal - start) / self.dt)

    def _set_joints(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        for joint, position, velocity in zip(self._joints, positions, velocities):
            self._client.resetJointState(self._robot, joint, position, velocity)

    def _touches_table(self) -> bool:
        """Whether the robot touches the table or the floor."""
        self._client.performCollisionDetection()
        return any(self._client.getContactPoints(self._robot, obstacle) for obstacle in (self._table, self._floor))

    def _pose_arm(self, grip_target: np.ndarray) -> None:
        """Put the arm where upstream's setup pulls it: from the zero pose, in a few IK
        passes (the straight zero pose is singular), then hold it there."""
        for _ in range(3):
            for joint, position in zip(self._joints, self._solve_ik(grip_target)):
                self._client.resetJointState(self._robot, joint, position, 0.0)

    def _joint_positions(self) -> np.ndarray:
        return np.array([state[0] for state in self._client.getJointStates(self._robot, self._joints)])

    # Observations
    # ------------

    def _grip_offset(self) -> np.ndarray:
        """The grip site relative to gripper_link once the gripper has its target orientation."""
        gripper = self._client.getLinkState(self._robot, self._gripper_link, computeForwardKinematics=1)
        grip = self._client.getLinkState(self._robot, self._grip_link, computeForwardKinematics=1)
        local, _ = self._client.multiplyTransforms(*self._client.invertTransform(gripper[4], gripper[5]), grip[4], grip[5])
        rotation = np.array(self._client.getMatrixFromQuaternion(GRIPPER_ORIENTATION)).reshape(3, 3)
        return rotation @ np.array(local)

    def _grip_position(self) -> np.ndarray:
        return np.array(self._client.getLinkState(self._robot, self._grip_link, computeForwardKinematics=1)[4])

    def _get_obs(self) -> dict[str, np.ndarray]:
        state = self._client.getLinkState(self._robot, self._grip_link, computeLinkVelocity=1, computeForwardKinematics=1)
        grip_position = np.array(state[4])
        grip_velocity = np.array(state[6]) * self.dt
        fingers = self._client.getJointStates(self._robot, self._fingers)
        finger_positions = np.array([joint[0] for joint in fingers])
        finger_velocities = np.array([joint[1] for joint in fingers]) * self.dt
        observation = np.concatenate([grip_position, finger_positions, grip_velocity, finger_velocities])
        return {
            "observation": observation,
            "achieved_goal": grip_position.copy(),
            "desired_goal": np.array(self.goal, dtype=np.float64),
        }

    # GoalEnv
    # -------

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> np.ndarray:
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def compute_terminated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> bool:
        # Fetch semantics: reaching the goal does not end the episode.
        return False

    def compute_truncated(self, achieved_goal: Any, desired_goal: Any, info: Any) -> bool:
        return False

    def close(self) -> None:
        if self._client is not None and self._client.isConnected():
            self._client.disconnect()
        super().close()


def build_pybullet(task: ReachTask, horizon: int) -> gym.Env:
    return gym.wrappers.TimeLimit(BulletFetchReachEnv(task), max_episode_steps=horizon)
