"""Frames of a run's final evaluation: the recorded grip trajectories replayed in the
run's own simulator. Runs inside the rendering process (see `reachbench.render.render_run`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from reachbench.core.errors import ReachbenchError
from reachbench.envs import EnvSpec
from reachbench.render.camera import Camera
from reachbench.runlog.reader import read_evaluation_episodes, read_run


class Replay(Protocol):
    def frame(self, grip: np.ndarray, goal: np.ndarray) -> np.ndarray: ...

    def grip(self) -> np.ndarray: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class EpisodeFrames:
    goal_index: int
    reached: bool
    horizon: int
    animation_steps: list[int]  # the episode steps the animation shows (0: after reset)
    filmstrip_steps: list[int]  # the episode steps the filmstrip shows
    frames: dict[int, np.ndarray]  # by step: every step either shows
    #: The largest distance between a replayed grip and the recorded one, m.
    replay_error: float


def open_replay(spec: EnvSpec, width: int, height: int, camera: Camera) -> Replay:
    # Imported here: the MuJoCo replay needs its OpenGL backend chosen before `mujoco` loads.
    if spec.sim == "mujoco":
        from reachbench.render.mujoco_replay import MujocoReplay

        return MujocoReplay(spec, width, height, camera)
    if spec.sim == "pybullet":
        from reachbench.render.pybullet_replay import BulletReplay

        return BulletReplay(spec, width, height, camera)
    raise ReachbenchError(f"no renderer for simulator {spec.sim!r}; allowed: mujoco, pybullet")


def animation_steps(horizon: int, stride: int) -> list[int]:
    """Every `stride`-th step from 0, and always the last one."""
    steps = list(range(0, horizon + 1, stride))
    return steps if steps[-1] == horizon else [*steps, horizon]


def filmstrip_steps(grip: np.ndarray, columns: int) -> list[int]:
    """Up to `columns` steps at which the grip first got evenly spaced shares of the way
    from its start to its final position, and the last step. Spread over the approach, not
    over time: a policy that reaches in 3 steps and then holds still shows its motion, not
    five copies of its final pose. A grip that never moved gets steps even in time."""
    grip = np.asarray(grip, dtype=np.float64)
    last = len(grip) - 1
    remaining = np.linalg.norm(grip - grip[-1], axis=1)
    if columns < 2 or remaining[0] < 1e-6:
        return sorted({int(round(s)) for s in np.linspace(0, last, max(columns, 1))} | {last})
    progress = 1.0 - remaining / remaining[0]
    # The first step at or beyond each share; np.argmax gives the first True.
    steps = {int(np.argmax(progress >= share - 1e-9)) for share in np.linspace(0.0, 1.0, columns)[:-1]}
    return sorted(steps | {last})


def final_evaluation_frames(
    log_path: Path, episodes: int, stride: int, columns: int, width: int, height: int, camera: Camera
) -> tuple[EnvSpec, list[EpisodeFrames]]:
    """Frames of the first `episodes` goals of the run's last evaluation (its final policy)."""
    if min(episodes, stride, columns, width, height) < 1:
        raise ReachbenchError(
            f"episodes, stride, columns, width and height must be >= 1; got {episodes}, {stride}, {columns}, {width}, {height}"
        )
    log = read_run(log_path)
    spec = EnvSpec.model_validate(log.config["env"])
    recorded = read_evaluation_episodes(log_path)
    if recorded.empty:
        raise ReachbenchError(
            f"{log_path}: has no /evaluation_episodes messages (logs made before evaluation trajectories were recorded lack them); rerun it"
        )
    final = recorded[recorded.step == recorded.step.max()].sort_values("goal_index").head(episodes)
    replay = open_replay(spec, width, height, camera)
    try:
        rendered = []
        for row in final.itertuples():
            grip, goal = np.asarray(row.grip, dtype=np.float64), np.asarray(row.goal, dtype=np.float64)
            horizon = len(grip) - 1
            animated, stripped = animation_steps(horizon, stride), filmstrip_steps(grip, columns)
            frames, error = {}, 0.0
            # In step order: each pose starts from the previous one, as the arm moved.
            for t in sorted(set(animated) | set(stripped)):
                frames[t] = replay.frame(grip[t], goal)
                error = max(error, float(np.linalg.norm(replay.grip() - grip[t])))
            rendered.append(EpisodeFrames(int(row.goal_index), bool(row.reached), horizon, animated, stripped, frames, error))
    finally:
        replay.close()
    return spec, rendered
