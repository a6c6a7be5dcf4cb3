"""Pictures of a run's behaviour: its final policy reaching a few evaluation goals.

`render_runs(logs, out_dir)` replays the grip trajectories that each run's last evaluation
recorded (`/evaluation_episodes`) in the run's own simulator, kinematically (MuJoCo: the
welded mocap target; PyBullet: the port's inverse kinematics), renders them offscreen
(MuJoCo through EGL or OSMesa, PyBullet through its TinyRenderer) and writes
`<run_id>.gif` (animated, every episode in turn) and `<run_id>.filmstrip.png` (one row per
episode). The rendering runs in a process of its own, one for all the logs: MuJoCo picks
its OpenGL backend from MUJOCO_GL when it is first imported, and the caller's process has
imported it already.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachbench.core.errors import ReachbenchError

# EGL runs headless with Mesa's software driver (Debian: libegl1, libegl-mesa0,
# libgl1-mesa-dri, libopengl0) and with a GPU driver alike; MUJOCO_GL=osmesa (libosmesa6)
# works too.
DEFAULT_MUJOCO_GL = "egl"


@dataclass(frozen=True)
class Rendering:
    log: Path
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


@dataclass(frozen=True)
class RenderFailure:
    """A log that could not be rendered (say, one written before logs kept evaluation paths)."""

    log: Path
    reason: str  # names the log


def _rendering(entry: dict[str, Any]) -> Rendering:
    return Rendering(
        log=Path(entry["log"]),
        run_id=entry["run_id"],
        sim=entry["sim"],
        animation=Path(entry["animation"]),
        filmstrip=Path(entry["filmstrip"]),
        frames=entry["frames"],
        frame_size=(entry["frame_size"][0], entry["frame_size"][1]),
        filmstrip_size=(entry["filmstrip_size"][0], entry["filmstrip_size"][1]),
        goals=entry["goals"],
        reached=entry["reached"],
        filmstrip_steps=entry["filmstrip_steps"],
        replay_error=entry["replay_error"],
    )


def render_runs(
    log_paths: Iterable[str | Path],
    out_dir: str | Path,
    episodes: int = 3,
    stride: int = 2,
    width: int = 200,
    height: int = 150,
    columns: int = 6,
    timeout_s: float = 1800,
) -> list[Rendering | RenderFailure]:
    """Render the final evaluation of each run log into `out_dir`, one result per log in
    order; a log that cannot be rendered gives a `RenderFailure` and the others go on.

    :param episodes: how many evaluation goals (the first ones) to show
    :param stride: a frame every `stride` env steps in the animation (the last step always)
    :param columns: frames per episode in the filmstrip (at most; spread over the approach)
    :raises ReachbenchError: when the rendering process itself fails (no OpenGL, say)
    """
    logs = [Path(p) for p in log_paths]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not logs:
        return []
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", DEFAULT_MUJOCO_GL)}
    with tempfile.TemporaryDirectory(prefix="reachbench-render-") as scratch:
        manifest = Path(scratch) / "manifest.json"
        command = [
            sys.executable,
            "-m",
            "reachbench.render",
            str(out_dir),
            *map(str, logs),
            "--manifest",
            str(manifest),
            "--episodes",
            str(episodes),
            "--stride",
            str(stride),
            "--width",
            str(width),
            "--height",
            str(height),
            "--columns",
            str(columns),
        ]
        try:
            done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise ReachbenchError(f"rendering {len(logs)} run logs took more than {timeout_s:.0f} s") from None
        if done.returncode != 0 or not manifest.exists():
            tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
            raise ReachbenchError(f"the rendering process failed (MUJOCO_GL={env['MUJOCO_GL']}): {tail}")
        entries = json.loads(manifest.read_text())
    return [RenderFailure(Path(e["log"]), e["error"]) if "error" in e else _rendering(e) for e in entries]


def render_run(log_path: str | Path, out_dir: str | Path, **options: Any) -> Rendering:
    """`render_runs` for one log; a log that cannot be rendered raises `ReachbenchError`."""
    (result,) = render_runs([log_path], out_dir, **options)
    if isinstance(result, RenderFailure):
        raise ReachbenchError(result.reason)
    return result
