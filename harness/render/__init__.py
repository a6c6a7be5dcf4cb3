"""Pictures of a run's behaviour: its final policy reaching a few evaluation goals.

`render_run(log, out_dir)` replays the grip trajectories that the run's last evaluation
recorded (`/evaluation_episodes`) in the run's own simulator, kinematically (MuJoCo: the
welded mocap target; PyBullet: the port's inverse kinematics), renders them offscreen
(MuJoCo through EGL or OSMesa, PyBullet through its TinyRenderer) and writes
`<run_id>.gif` (animated, every episode in turn) and `<run_id>.filmstrip.png` (one row per
episode). The rendering runs in a process of its own: MuJoCo picks its OpenGL backend from
MUJOCO_GL when it is first imported, and the caller's process has imported it already.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from harness.errors import ReachbenchError

# EGL runs headless with Mesa's software driver (Debian: libegl1, libegl-mesa0,
# libgl1-mesa-dri) and with a GPU driver alike; MUJOCO_GL=osmesa (libosmesa6) works too.
DEFAULT_MUJOCO_GL = "egl"


@dataclass(frozen=True)
class Rendering:
    run_id: str
    sim: str
    animation: Path  # GIF, looping
    filmstrip: Path  # PNG
    frames: int  # in the animation
    frame_size: tuple[int, int]  # (width, height) of one frame
    filmstrip_size: tuple[int, int]
    goals: list[int]  # evaluation goal indices shown, in order
    reached: list[bool]  # whether each reached its goal at some step
    filmstrip_steps: list[list[int]]  # per goal, the steps its filmstrip row shows
    replay_error: float  # the largest distance of a replayed grip from the recorded one, m


def render_run(
    log_path: str | Path,
    out_dir: str | Path,
    episodes: int = 3,
    stride: int = 2,
    width: int = 200,
    height: int = 150,
    columns: int = 6,
    timeout_s: float = 600,
) -> Rendering:
    """Render the final evaluation of the run log `log_path` into `out_dir`.

    :param episodes: how many evaluation goals (the first ones) to show
    :param stride: a frame every `stride` env steps (the last step is always shown)
    :param columns: frames per episode in the filmstrip (at most; spread over the approach)
    """
    log_path, out_dir = Path(log_path), Path(out_dir)
    if not log_path.is_file():
        raise ReachbenchError(f"{log_path}: no such run log")
    out_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", DEFAULT_MUJOCO_GL)}
    command = [
        sys.executable, "-m", "harness.render", str(log_path), str(out_dir),
        "--episodes", str(episodes), "--stride", str(stride), "--width", str(width),
        "--height", str(height), "--columns", str(columns),
    ]
    try:
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise ReachbenchError(f"{log_path}: rendering took more than {timeout_s:.0f} s") from None
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise ReachbenchError(f"{log_path}: rendering failed (MUJOCO_GL={env['MUJOCO_GL']}): {tail}")
    manifest = json.loads(done.stdout.strip().splitlines()[-1])
    return Rendering(
        run_id=manifest["run_id"],
        sim=manifest["sim"],
        animation=Path(manifest["animation"]),
        filmstrip=Path(manifest["filmstrip"]),
        frames=manifest["frames"],
        frame_size=tuple(manifest["frame_size"]),
        filmstrip_size=tuple(manifest["filmstrip_size"]),
        goals=manifest["goals"],
        reached=manifest["reached"],
        filmstrip_steps=manifest["filmstrip_steps"],
        replay_error=manifest["replay_error"],
    )
