"""A URDF of the Fetch arm, derived from gymnasium-robotics' FetchReach MJCF.

The MJCF is compiled with MuJoCo and the kinematic tree read from the compiled model
(body frames, joint axes and ranges, inertials and damping, with MJCF defaults and
classes already applied), so the URDF cannot drift from the model the MuJoCo env uses.
Mesh geoms refer to the installed gymnasium-robotics STL files by absolute path; nothing
is copied into the repository.

Only the joints that move in FetchReach are joints of the URDF: the 7 arm joints and
the 2 finger slides. The base slides (damping 1e11), the torso lift (damping 1e7) and the
head joints are fixed at their initial values; cameras and other frames without geometry
are left out. A massless `grip` link marks the MJCF site `robot0:grip`, which FetchReach
observes.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import gymnasium_robotics
import mujoco
import numpy as np

ASSETS_DIR = Path(gymnasium_robotics.__file__).parent / "envs" / "assets"
REACH_XML = ASSETS_DIR / "fetch" / "reach.xml"
MESH_DIR = ASSETS_DIR / "stls" / "fetch"

PREFIX = "robot0:"
ROOT_BODY = "robot0:base_link"
GRIP_SITE = "robot0:grip"
# gymnasium-robotics' MujocoFetchReachEnv sets these initial base slides; the slides'
# damping of 1e11 keeps them there, so the URDF's fixed base starts at this offset.
BASE_SLIDES = {"robot0:slide0": 0.4049, "robot0:slide1": 0.48, "robot0:slide2": 0.0}
MOVING_JOINTS = (
    "robot0:shoulder_pan_joint",
    "robot0:shoulder_lift_joint",
    "robot0:upperarm_roll_joint",
    "robot0:elbow_flex_joint",
    "robot0:forearm_roll_joint",
    "robot0:wrist_flex_joint",
    "robot0:wrist_roll_joint",
    "robot0:r_gripper_finger_joint",
    "robot0:l_gripper_finger_joint",
)
# PyBullet dislikes massless links in a multibody; frames with no mass get this much.
MIN_MASS = 1e-3
MIN_INERTIA = 1e-6


@dataclass(frozen=True)
class FetchKinematics:
    """What the PyBullet env needs to know about the URDF it loads."""

    urdf: str
    base_position: np.ndarray
    arm_joints: tuple[str, ...]
    finger_joints: tuple[str, ...]
    gripper_link: str
    grip_link: str


def link_name(body: str) -> str:
    return body.removeprefix(PREFIX)


def _quat_to_rpy(wxyz: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw of a MuJoCo (w, x, y, z) quaternion."""
    w, x, y, z = wxyz / np.linalg.norm(wxyz)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{float(v):.10g}" for v in values)


def _origin(parent: ET.Element, xyz: np.ndarray, wxyz: np.ndarray) -> None:
    ET.SubElement(parent, "origin", xyz=_fmt(xyz), rpy=_fmt(_quat_to_rpy(wxyz)))


def _mesh_files() -> dict[str, str]:
    """Mesh asset name -> STL file, from the MJCF's shared asset list."""
    shared = ET.parse(REACH_XML.parent / "shared.xml").getroot()
    return {mesh.get("name", ""): str(MESH_DIR / mesh.get("file", "")) for mesh in shared.iter("mesh")}


def _body_geoms(model: mujoco.MjModel, body: int, mesh_files: dict[str, str]) -> list[ET.Element]:
    """Collision elements of one body: its STL meshes (in the body frame, as the MJCF
    places them) and its boxes."""
    elements = []
    for geom in np.flatnonzero(model.geom_bodyid == body):
        collision = ET.Element("collision")
        geometry = ET.Element("geometry")
        if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH:
            mesh = model.mesh(model.geom_dataid[geom]).name
            # MuJoCo re-centres meshes on compile; the STL itself sits at the body origin.
            _origin(collision, np.zeros(3), np.array([1.0, 0, 0, 0]))
            ET.SubElement(geometry, "mesh", filename=mesh_files[mesh])
        elif model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX:
            _origin(collision, model.geom_pos[geom], model.geom_quat[geom])
            ET.SubElement(geometry, "box", size=_fmt(2 * model.geom_size[geom]))
        else:
            continue
        collision.append(geometry)
        elements.append(collision)
    return elements


def _inertial(model: mujoco.MjModel, body: int) -> ET.Element:
    inertial = ET.Element("inertial")
    _origin(inertial, model.body_ipos[body], model.body_iquat[body])
    ET.SubElement(inertial, "mass", value=f"{max(float(model.body_mass[body]), MIN_MASS):.10g}")
    ixx, iyy, izz = np.maximum(model.body_inertia[body], MIN_INERTIA)
    ET.SubElement(inertial, "inertia", ixx=f"{ixx:.10g}", iyy=f"{iyy:.10g}", izz=f"{izz:.10g}", ixy="0", ixz="0", iyz="0")
    return inertial


def _keeps(model: mujoco.MjModel, body: int) -> bool:
    """Bodies with geometry, or with descendants that have some; cameras go."""
    children = np.flatnonzero(model.body_parentid == body)
    has_geom = bool(np.any(model.geom_bodyid == body))
    return has_geom or any(_keeps(model, int(child)) for child in children if child != body)


def _joint_element(model: mujoco.MjModel, body: int, parent_link: str, child_link: str) -> ET.Element:
    joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] == body]
    moving = [j for j in joints if model.joint(j).name in MOVING_JOINTS]
    element = ET.Element("joint")
    if not moving:
        element.set("name", f"{child_link}_fixed")
        element.set("type", "fixed")
    else:
        (joint,) = moving
        is_slide = model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_SLIDE
        limited = bool(model.jnt_limited[joint])
        element.set("name", link_name(model.joint(joint).name))
        element.set("type", "prismatic" if is_slide else ("revolute" if limited else "continuous"))
    _origin(element, model.body_pos[body], model.body_quat[body])
    ET.SubElement(element, "parent", link=parent_link)
    ET.SubElement(element, "child", link=child_link)
    if moving:
        ET.SubElement(element, "axis", xyz=_fmt(model.jnt_axis[joint]))
        lower, upper = model.jnt_range[joint] if limited else (0.0, 0.0)
        ET.SubElement(element, "limit", lower=f"{lower:.10g}", upper=f"{upper:.10g}", effort="1000", velocity="10")
        ET.SubElement(element, "dynamics", damping=f"{float(model.dof_damping[model.jnt_dofadr[joint]]):.10g}")
    return element


def _add_body(robot: ET.Element, model: mujoco.MjModel, body: int, mesh_files: dict[str, str]) -> None:
    name = link_name(model.body(body).name)
    link = ET.SubElement(robot, "link", name=name)
    link.append(_inertial(model, body))
    link.extend(_body_geoms(model, body, mesh_files))
    for child in np.flatnonzero(model.body_parentid == body):
        child = int(child)
        if child == body or not _keeps(model, child):
            continue
        robot.append(_joint_element(model, child, name, link_name(model.body(child).name)))
        _add_body(robot, model, child, mesh_files)


def _add_grip_site(robot: ET.Element, model: mujoco.MjModel) -> str:
    site = model.site(GRIP_SITE)
    parent = link_name(model.body(int(site.bodyid[0])).name)
    name = link_name(GRIP_SITE)
    link = ET.SubElement(robot, "link", name=name)
    link.append(_inertial_massless())
    joint = ET.SubElement(robot, "joint", name=f"{name}_fixed", type="fixed")
    _origin(joint, site.pos, site.quat)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=name)
    return name


def _inertial_massless() -> ET.Element:
    inertial = ET.Element("inertial")
    ET.SubElement(inertial, "mass", value=f"{MIN_MASS:g}")
    ET.SubElement(
        inertial, "inertia", ixx=f"{MIN_INERTIA:g}", iyy=f"{MIN_INERTIA:g}", izz=f"{MIN_INERTIA:g}", ixy="0", ixz="0", iyz="0"
    )
    return inertial


def load_fetch_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(os.fspath(REACH_XML))


def fetch_kinematics(model: mujoco.MjModel | None = None) -> FetchKinematics:
    """The Fetch URDF (as text) and where its fixed base stands in the world."""
    model = load_fetch_model() if model is None else model
    root = model.body(ROOT_BODY).id
    robot = ET.Element("robot", name="fetch")
    _add_body(robot, model, root, _mesh_files())
    grip = _add_grip_site(robot, model)
    ET.indent(robot)
    slides = np.array([BASE_SLIDES[f"robot0:slide{axis}"] for axis in range(3)])
    fingers = tuple(link_name(j) for j in MOVING_JOINTS if "finger" in j)
    return FetchKinematics(
        urdf=ET.tostring(robot, encoding="unicode"),
        base_position=model.body_pos[root] + slides,
        arm_joints=tuple(link_name(j) for j in MOVING_JOINTS if "finger" not in j),
        finger_joints=fingers,
        gripper_link="gripper_link",
        grip_link=grip,
    )


def write_fetch_urdf(path: Path) -> FetchKinematics:
    """Write the URDF to `path` (PyBullet loads URDFs from files only)."""
    kinematics = fetch_kinematics()
    path.write_text(kinematics.urdf)
    return kinematics
