"""FetchReach on MuJoCo: gymnasium-robotics' FetchReach-v4 with its task delegated to ReachTask.

`TaskFetchReachEnv` is FetchReach-v4 with the per-step name lookups taken out (`_FastFetchReachSteps`):
upstream resolves every robot joint, the grip site and the mocap weld by name on every step
(`mj_name2id` through `mujoco_utils`), about a third of a whole step's time (0.7 -> 0.47 ms). The ids
and addresses are resolved once, when the model is loaded, and the same arrays are then indexed
directly with the same arithmetic in the same order, so observations, rewards, infos and successes
are bit-for-bit those of `UpstreamTaskFetchReachEnv` (the unmodified upstream path, kept as the
reference the tests compare against). Physics (mj_step, substeps, mj_forward), resets and goal
sampling are upstream's, untouched.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium_robotics.envs.fetch.fetch_env import MujocoFetchEnv
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv

from harness.envs.task import ReachTask

_ONE_DOF_JOINTS = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
# The fingers upstream's `_step_callback` pins to 0 when the gripper is blocked (always, in Reach).
_FINGER_JOINTS = ("robot0:l_gripper_finger_joint", "robot0:r_gripper_finger_joint")


class UpstreamTaskFetchReachEnv(MujocoFetchReachEnv):
    """FetchReach-v4 physics and observations, computed by upstream's code; goals, reward and
    success from a ReachTask. The reference that `TaskFetchReachEnv` must match bit for bit."""

    def __init__(self, task: ReachTask, **kwargs: Any) -> None:
        # Set before the base constructor: it samples a first goal.
        self.task = task
        super().__init__(reward_type=task.reward, **kwargs)

    def _sample_goal(self) -> np.ndarray:
        return self.task.sample_goal(self.np_random, self.initial_gripper_xpos[:3])

    def compute_reward(self, achieved_goal: Any, goal: Any, info: Any) -> np.ndarray:
        return self.task.compute_reward(achieved_goal, goal, info)

    def _is_success(self, achieved_goal: Any, desired_goal: Any) -> np.ndarray:
        return self.task.is_success(achieved_goal, desired_goal)


class _FastFetchReachSteps:
    """Upstream MujocoFetchEnv's per-step methods with ids resolved once (Reach: no object).

    Each override below says which upstream code it replaces; the numbers are the same.
    """

    def _initialize_simulation(self) -> None:
        # The model is loaded here, and BaseRobotEnv.__init__ calls _get_obs right after:
        # resolve the ids now so that the very first observation takes the fast path too.
        super()._initialize_simulation()  # type: ignore[misc]
        model, names = self.model, self._model_names
        # The fast path covers FetchReach's model only (the object parts of the obs are empty).
        assert not self.has_object, "the fast Fetch path has no object observations"
        self._grip_site = names.site_name2id["robot0:grip"]
        # generate_mujoco_observations' dt, same expression (n_substeps * timestep).
        self._obs_dt = self.n_substeps * model.opt.timestep
        # mj_jacSite zeroes its output before filling it, so one buffer serves every step
        # (upstream allocates np.zeros((3, nv)) each time).
        self._jacp = np.zeros((3, model.nv))
        # robot_get_obs: the "robot*" joints in id order; only the last two (the fingers) are
        # observed. All are 1-dof, so each joint's qpos/qvel slice is one element.
        robot = [names.joint_name2id[n] for n in names.joint_names if n.startswith("robot")]
        assert all(model.jnt_type[j] in _ONE_DOF_JOINTS for j in robot)
        self._gripper_qpos = np.array(model.jnt_qposadr[robot][-2:])
        self._gripper_dof = np.array(model.jnt_dofadr[robot][-2:])
        # _step_callback's set_joint_qpos(name, 0.0) on both fingers.
        self._blocked_qpos = np.array([model.jnt_qposadr[names.joint_name2id[n]] for n in _FINGER_JOINTS])
        # reset_mocap2body_xpos: the (mocap, welded body) pairs of the weld equalities.
        welds = []
        for eq_type, obj1, obj2 in zip(model.eq_type, model.eq_obj1id, model.eq_obj2id):
            if eq_type != mujoco.mjtEq.mjEQ_WELD:
                continue
            mocap, body = model.body_mocapid[obj1], obj2
            if mocap == -1:
                mocap, body = model.body_mocapid[obj2], obj1
            assert mocap != -1
            welds.append((int(mocap), int(body)))
        self._welds = tuple(welds)

    def _set_action(self, action: np.ndarray) -> None:
        # BaseFetchEnv._set_action (the 9-vector [pos*0.05, quat, fingers]; no lookups) unchanged,
        # then MujocoFetchEnv._set_action's ctrl_set_action and mocap_set_action inlined.
        action = super(MujocoFetchEnv, self)._set_action(action)  # type: ignore[misc]
        model, data = self.model, self.data
        if model.nu:  # FetchReach has no actuators: upstream's ctrl_set_action does nothing
            self._utils.ctrl_set_action(model, data, action)
        if model.nmocap > 0:
            mocap_action = action[: model.nmocap * 7].reshape(model.nmocap, 7)
            for mocap, body in self._welds:  # reset_mocap2body_xpos
                data.mocap_pos[mocap][:] = data.xpos[body]
                data.mocap_quat[mocap][:] = data.xquat[body]
            data.mocap_pos[:] = data.mocap_pos + mocap_action[:, :3]
            data.mocap_quat[:] = data.mocap_quat + mocap_action[:, 3:]

    def _step_callback(self) -> None:
        if self.block_gripper:
            self.data.qpos[self._blocked_qpos] = 0.0
            self._mujoco.mj_forward(self.model, self.data)

    def generate_mujoco_observations(self) -> tuple[np.ndarray, ...]:
        data = self.data
        dt = self._obs_dt
        grip_pos = data.site_xpos[self._grip_site]  # a view, as get_site_xpos returns
        mujoco.mj_jacSite(self.model, data, self._jacp, None, self._grip_site)
        grip_velp = (self._jacp @ data.qvel) * dt  # get_site_xvelp(...) * dt
        empty = np.zeros(0)
        gripper_state = data.qpos[self._gripper_qpos]  # robot_qpos[-2:]
        gripper_vel = data.qvel[self._gripper_dof] * dt  # robot_qvel[-2:] * dt
        return (grip_pos, empty, empty, gripper_state, empty, empty, empty, grip_velp, gripper_vel)

    def _get_obs(self) -> dict[str, np.ndarray]:
        # BaseFetchEnv._get_obs without the five empty object parts (concatenating them adds
        # nothing) and without copying arrays that are already fresh.
        grip_pos, _, _, gripper_state, _, _, _, grip_velp, gripper_vel = self.generate_mujoco_observations()
        return {
            "observation": np.concatenate([grip_pos, gripper_state, grip_velp, gripper_vel]),
            "achieved_goal": grip_pos.copy(),
            "desired_goal": self.goal.copy(),
        }


class TaskFetchReachEnv(_FastFetchReachSteps, UpstreamTaskFetchReachEnv):
    """FetchReach-v4 physics and observations; goals, reward and success from a ReachTask.

    Bit-identical to `UpstreamTaskFetchReachEnv`, with the per-step name lookups resolved once.
    """


def build_mujoco(task: ReachTask, horizon: int) -> gym.Env:
    return gym.wrappers.TimeLimit(TaskFetchReachEnv(task), max_episode_steps=horizon)
