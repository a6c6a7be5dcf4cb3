import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from reachbench.envs import EnvSpec, ReachTask, make_env, upstream_env_id
from reachbench.envs.fetch_urdf import fetch_kinematics, link_name, load_fetch_model
from reachbench.envs.pybullet_fetch import DENSE_ID, SPARSE_ID, BulletFetchReachEnv
from reachbench.envs.task import TABLE_TOP_Z


@pytest.fixture(scope="module")
def bullet():
    env = BulletFetchReachEnv(ReachTask())
    yield env
    env.close()


@pytest.fixture(scope="module")
def mujoco_env():
    return make_env(EnvSpec()).unwrapped


@pytest.mark.parametrize("env_id", [SPARSE_ID, DENSE_ID])
def test_registered_ids_pass_gymnasium_and_sb3_checkers(env_id):
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == 50
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    expected = "dense" if env_id == DENSE_ID else "sparse"
    assert env.unwrapped.task.reward == expected
    env.close()


def test_spec_builds_the_port_and_names_its_id():
    spec = EnvSpec(sim="pybullet", reward="dense", horizon=3)
    env = make_env(spec)
    assert upstream_env_id(spec) == DENSE_ID
    env.reset(seed=0)
    flags = [env.step(np.zeros(4))[2:4] for _ in range(3)]
    assert flags == [(False, False), (False, False), (False, True)]
    env.close()


def test_urdf_kinematics_agree_with_the_mjcf(bullet, mujoco_env):
    """Forward kinematics of the generated URDF at MuJoCo's arm posture."""
    model, data = mujoco_env.model, mujoco_env.data
    client, robot = bullet._client, bullet._robot
    state = client.saveState()
    kinematics = fetch_kinematics(model)
    for joint, name in zip(bullet._joints, kinematics.arm_joints + kinematics.finger_joints):
        client.resetJointState(robot, joint, data.qpos[model.jnt_qposadr[model.joint(f"robot0:{name}").id]])
    grip = np.array(client.getLinkState(robot, bullet._grip_link, computeForwardKinematics=1)[4])
    shoulder_pan = [i for i in range(client.getNumJoints(robot)) if client.getJointInfo(robot, i)[12] == b"shoulder_pan_link"]
    shoulder = np.array(client.getLinkState(robot, shoulder_pan[0], computeForwardKinematics=1)[4])
    client.restoreState(state)
    # The URDF fixes MuJoCo's torso lift at 0; MuJoCo's has crept up by ~1 mm here.
    torso = data.qpos[model.jnt_qposadr[model.joint("robot0:torso_lift_joint").id]]
    offset = np.array([0, 0, torso])
    np.testing.assert_allclose(grip + offset, data.site_xpos[model.site("robot0:grip").id], atol=1e-4)
    np.testing.assert_allclose(shoulder + offset, data.xpos[model.body("robot0:shoulder_pan_link").id], atol=1e-4)
    assert link_name("robot0:gripper_link") == "gripper_link"
    assert load_fetch_model().nbody == model.nbody


def test_initial_grip_and_goal_box_match_mujoco(bullet, mujoco_env):
    assert np.linalg.norm(bullet.initial_gripper_xpos - mujoco_env.initial_gripper_xpos) < 0.01
    task = ReachTask()
    low_b, high_b = task.goal_box(bullet.initial_gripper_xpos)
    low_m, high_m = task.goal_box(mujoco_env.initial_gripper_xpos)
    np.testing.assert_allclose(high_b - low_b, high_m - low_m)
    np.testing.assert_allclose(low_b, low_m, atol=0.01)
    # Same seed, same goal offset from the initial grip: the goal streams agree.
    for seed in range(3):
        goal_b = bullet.reset(seed=seed)[0]["desired_goal"]
        goal_m = mujoco_env.reset(seed=seed)[0]["desired_goal"]
        np.testing.assert_allclose(goal_b - bullet.initial_gripper_xpos, goal_m - mujoco_env.initial_gripper_xpos, atol=1e-12)


def test_same_actions_give_nearby_grip_trajectories(bullet, mujoco_env):
    mean_errors = []
    for seed in range(3):
        ours, _ = bullet.reset(seed=seed)
        theirs, _ = mujoco_env.reset(seed=seed)
        errors = []
        for action in np.random.default_rng(seed).uniform(-1, 1, size=(20, 4)):
            ours = bullet.step(action)[0]
            theirs = mujoco_env.step(action)[0]
            errors.append(np.linalg.norm(ours["achieved_goal"] - theirs["achieved_goal"]))
        mean_errors.append(np.mean(errors))
    assert max(mean_errors) < 0.01, mean_errors


def test_compute_reward_is_identical_and_vectorised(mujoco_env):
    rng = np.random.default_rng(0)
    achieved = rng.uniform(1.2, 1.5, size=(64, 3))
    desired = achieved + rng.normal(0.0, 0.04, size=(64, 3))
    for reward in ("sparse", "dense"):
        env = BulletFetchReachEnv(ReachTask(reward=reward))
        upstream = make_env(EnvSpec(reward=reward)).unwrapped
        ours = env.compute_reward(achieved, desired, None)
        assert ours.shape == (64,)
        np.testing.assert_array_equal(ours, upstream.compute_reward(achieved, desired, None))
        env.close()


def test_observation_layout_and_no_termination_on_success(bullet):
    obs, _ = bullet.reset(seed=0)
    assert obs["observation"].shape == (10,)
    np.testing.assert_array_equal(obs["observation"][:3], obs["achieved_goal"])
    np.testing.assert_array_equal(obs["observation"][3:5], [0.0, 0.0])
    bullet.goal = obs["achieved_goal"].copy()
    obs, reward, terminated, truncated, info = bullet.step(np.array([0.0, 0.0, 0.0, 1.0]))
    assert (reward, terminated, truncated, info["is_success"]) == (0.0, False, False, 1.0)
    # One full step along x: about 0.032 m, as FetchReach-v4's weld moves it.
    start = bullet.reset(seed=0)[0]["achieved_goal"]
    moved = bullet.step(np.array([1.0, 0.0, 0.0, 0.0]))[0]
    assert moved["achieved_goal"][0] - start[0] == pytest.approx(0.0325, abs=0.002)
    # The velocity is the step's joint velocity mapped at the new posture: linearised.
    assert moved["observation"][5] == pytest.approx(moved["achieved_goal"][0] - start[0], abs=3e-3)


def test_seeded_resets_are_deterministic():
    first, second = BulletFetchReachEnv(ReachTask()), BulletFetchReachEnv(ReachTask())
    actions = np.random.default_rng(1).uniform(-1, 1, size=(15, 4))
    for env in (first, second):
        env.trajectory = [env.reset(seed=5)[0]["observation"]] + [env.step(a)[0]["observation"] for a in actions]
    replay = [first.reset(seed=5)[0]["observation"]] + [first.step(a)[0]["observation"] for a in actions]
    np.testing.assert_array_equal(first.trajectory, second.trajectory)
    np.testing.assert_array_equal(first.trajectory, replay)
    first.close()
    second.close()


@pytest.mark.slow
def test_random_actions_stay_in_the_workspace(bullet):
    """1,000 random steps without a reset: no NaN, the grip within the arm's reach,
    above the floor and never through the table top."""
    client, robot = bullet._client, bullet._robot
    lift = [i for i in range(client.getNumJoints(robot)) if client.getJointInfo(robot, i)[1] == b"shoulder_lift_joint"][0]
    shoulder = np.array(client.getLinkState(robot, lift, computeForwardKinematics=1)[4])
    reach = 0.219 + 0.133 + 0.197 + 0.1245 + 0.1385 + 0.1664 + 0.02  # MJCF link offsets to the grip
    bullet.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(1000):
        obs = bullet.step(rng.uniform(-1, 1, size=4))[0]["observation"]
        assert np.all(np.isfinite(obs))
        grip = obs[:3]
        assert np.linalg.norm(grip - shoulder) <= reach + 1e-3
        assert grip[2] > 0.0
        over_table = abs(grip[0] - 1.3) < 0.25 and abs(grip[1] - 0.75) < 0.35
        assert not over_table or grip[2] > TABLE_TOP_Z
