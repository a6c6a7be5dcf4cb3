"""FetchReach on MuJoCo: gymnasium-robotics' FetchReach-v4 with its task delegated to ReachTask.

`TaskFetchReachEnv` is FetchReach-v4 with the per-step name lookups taken out (`_FastFetchReachSteps`):
upstream resolves every robot joint, the grip site and the mocap weld by name on every step
(`mj_name2id` through `mujoco_utils`), about a third of a whole step's time (0.7 -> 0.47 ms). The ids
and addresses are resolved once, when the model is loaded, and the same arrays are then indexed
directly with the same arithmetic in the same order, so observations, rewards, infos and successes
are bit-for-bit those of `UpstreamTaskFetchReachEnv` (the unmodified upstream path, kept as the
reference the tests compare against). Physics (mj_step, substeps, mj_forward), resets and goal
sampling are upstream's, untouched.

The compiled MjModel (mostly the Fetch robot's meshes, ~11 MB) is loaded once per process and XML
path and shared by every `TaskFetchReachEnv` built without a `render_mode`; each env has its own
MjData (see `_shared_model` for why that is safe).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium_robotics.envs.fetch.fetch_env import MujocoFetchEnv
from gymnasium_robotics.envs.fetch.reach import MujocoFetchReachEnv

from reachbench.envs.task import ReachTask

_ONE_DOF_JOINTS = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)
# The fingers upstream's `_step_callback` pins to 0 when the gripper is blocked (always, in Reach).
_FINGER_JOINTS = ("robot0:l_gripper_finger_joint", "robot0:r_gripper_finger_joint")

# One compiled model per XML path, shared by the envs of this process that do not render.
_SHARED_MODELS: dict[str, mujoco.MjModel] = {}


def _shared_model(fullpath: str) -> mujoco.MjModel:
    """The process's MjModel for `fullpath`, loaded from XML on first use.

    Why sharing is safe: MuJoCo only reads the model while simulating (mj_step, mj_forward,
    mj_jacSite, mj_resetData take it const); all simulation state is in each env's own MjData.
    The only writes upstream FetchReach-v4 (gymnasium-robotics 1.4.2) makes into the model are
      - `_initialize_simulation`: `model.vis.global_.offwidth/offheight = width/height`, the
        offscreen buffer size -- read only by rendering;
      - `_env_setup` -> `mujoco_utils.reset_mocap_welds`: `eq_data[weld, :7] = [0,0,0,0,0,0,1]`,
        the same constants for every env, so idempotent (a second env writing them changes nothing,
        and a fresh XML load followed by that write gives the same model: the tests compare the
        shared envs with upstream's own, unshared path bit for bit);
      - `_render_callback` (called only by `render()`, or by a renderer such as
        reachbench/render/mujoco_replay.py): `model.site_pos[target0] = goal - offset`, the target
        marker -- per-env state. target0 is a visual site (no sensor, tendon or contact uses it),
        so it never changes physics or observations of other envs, but two envs rendering
        interleaved on one model would draw each other's target (the offset is computed from the
        env's data against the model's current site_pos). Hence an env built with a `render_mode`
        gets a private model (not from this cache), and only `render_mode=None` envs share.
    Our fast path (`_FastFetchReachSteps`) writes nothing into the model.
    Caveat: reachbench/render/mujoco_replay.py builds its env through `make_env` (no render_mode), so
    it shares, and it also writes the visual-only `site_size[target0]`, `vis.global_` offscreen
    size and `fovy`. That is correct as it is used: each replay runs in a rendering process of its
    own, one replay at a time (the next one's reset re-runs mj_forward against the model's current
    site_pos before it draws); none of those fields affects physics.
    """
    model = _SHARED_MODELS.get(fullpath)
    if model is None:
        model = _SHARED_MODELS[fullpath] = mujoco.MjModel.from_xml_path(fullpath)
    return model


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

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        # Read here: BaseRobotEnv sets self.render_mode only after _initialize_simulation.
        # An env that renders writes its target into the model: it gets a private one.
        self._shares_model = kwargs.get("render_mode") is None
        super().__init__(*args, **kwargs)

    def _initialize_simulation(self) -> None:
        # MujocoRobotEnv._initialize_simulation (gymnasium-robotics 1.4.2), line for line, but for
        # the model: the process's shared one (`_shared_model`) unless this env renders. Everything
        # else is per env as upstream has it: its own MjData, name tables, offscreen size, the
        # _env_setup on its own data and the copies of the initial state.
        if self._shares_model:
            self.model = _shared_model(self.fullpath)
        else:
            self.model = self._mujoco.MjModel.from_xml_path(self.fullpath)
        self.data = self._mujoco.MjData(self.model)
        self._model_names = self._utils.MujocoModelNames(self.model)
        self.model.vis.global_.offwidth = self.width
        self.model.vis.global_.offheight = self.height
        self._env_setup(initial_qpos=self.initial_qpos)
        self.initial_time = self.data.time
        self.initial_qpos = np.copy(self.data.qpos)
        self.initial_qvel = np.copy(self.data.qvel)

        # BaseRobotEnv.__init__ calls _get_obs right after this: resolve the ids now so that the
        # very first observation takes the fast path too.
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
