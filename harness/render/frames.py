"""Frames of a run's final evaluation: the recorded grip trajectories replayed in the
run's own simulator. Runs inside the rendering process (see `harness.render.render_run`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from harness.envs import EnvSpec
from harness.errors import ReachbenchError
from harness.render.camera import Camera
from harness.runlog.reader import read_evaluation_episodes, read_run


class Replay(Protocol):
    def frame(self, grip: np.ndarray, goal: np.ndarray) -> np.ndarray: ...

    def grip(self) -> np.ndarray: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class EpisodeFrames:
    goal_index: int
    reached: bool
    steps: list[int]  # the episode step each frame shows (0: after reset)
    frames: list[np.ndarray]
    #: The largest distance between a replayed grip and the recorded one, m.
    replay_error: float


def open_replay(spec: EnvSpec, width: int, height: int, camera: Camera) -> Replay:
    # Imported here: the MuJoCo replay needs its OpenGL backend chosen before `mujoco` loads.
    if spec.sim == "mujoco":
        from harness.render.mujoco_replay import MujocoReplay

        return MujocoReplay(spec, width, height, camera)
    if spec.sim == "pybullet":
        from harness.render.pybullet_replay import BulletReplay

        return BulletReplay(spec, width, height, camera)
    raise ReachbenchError(f"no renderer for simulator {spec.sim!r}; allowed: mujoco, pybullet")


def frame_steps(horizon: int, stride: int) -> list[int]:
    """Every `stride`-th step from 0, and always the last one."""
    steps = list(range(0, horizon + 1, stride))
    return steps if steps[-1] == horizon else [*steps, horizon]


def final_evaluation_frames(
    log_path: Path, episodes: int, stride: int, width: int, height: int, camera: Camera
) -> tuple[EnvSpec, list[EpisodeFrames]]:
    """Frames of the first `episodes` goals of the run's last evaluation (its final policy)."""
    if episodes < 1 or stride < 1 or width < 1 or height < 1:
        raise ReachbenchError(f"episodes, stride, width and height must be >= 1; got {episodes}, {stride}, {width}, {height}")
    log = read_run(log_path)
    spec = EnvSpec.model_validate(log.config["env"])
    recorded = read_evaluation_episodes(log_path)
    if recorded.empty:
        raise ReachbenchError(f"{log_path}: has no /evaluation_episodes messages (written by reachbench since issue 17); rerun it")
    final = recorded[recorded.step == recorded.step.max()].sort_values("goal_index").head(episodes)
    replay = open_replay(spec, width, height, camera)
    try:
        rendered = []
        for row in final.itertuples():
            grip = np.asarray(row.grip, dtype=np.float64)
            steps = frame_steps(len(grip) - 1, stride)
            frames, error = [], 0.0
            for t in steps:
                frames.append(replay.frame(grip[t], np.asarray(row.goal)))
                error = max(error, float(np.linalg.norm(replay.grip() - grip[t])))
            rendered.append(EpisodeFrames(int(row.goal_index), bool(row.reached), steps, frames, error))
    finally:
        replay.close()
    return spec, rendered
