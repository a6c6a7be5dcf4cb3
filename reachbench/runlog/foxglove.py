"""Grip and goal trajectories as Foxglove `foxglove.SceneUpdate` messages (JSON-encoded).

Foxglove's 3D panel draws these without any reachbench code: every entity is in the
`world` frame (FetchReach's world frame: metres, z up), so no transform is needed. Each
message replaces the entities of the previous one on its topic (same ids, no lifetime),
so moving along the timeline shows the latest evaluation's episodes. Training episodes
are not drawn: as SceneUpdates they would add about half again to a log's size.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from reachbench.envs.task import ReachTask

if TYPE_CHECKING:
    from reachbench.core.protocol import EvalResult

FRAME = "world"
# FetchReach's table: body table0 at (1.3, 0.75, 0.2), a box of half-extents (0.25, 0.35, 0.2).
TABLE_CENTER = (1.3, 0.75, 0.2)
TABLE_SIZE = (0.5, 0.7, 0.4)
# The goal is drawn as the ball inside which the grip counts as success.
SUCCESS_DIAMETER = 2 * ReachTask().distance_threshold
GRIP_DIAMETER = 0.02
PATH_THICKNESS = 0.004  # metres (not scale-invariant, so it reads as a tube in 3D)
LINE_STRIP = 0  # foxglove.LineType

REACHED = (0.15, 0.75, 0.25, 0.35)
MISSED = (0.9, 0.2, 0.15, 0.35)
PATH = (0.1, 0.35, 0.9, 1.0)
TABLE = (0.55, 0.45, 0.35, 0.5)

_IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def _time(log_time_ns: int) -> dict[str, int]:
    seconds, nanoseconds = divmod(int(log_time_ns), 1_000_000_000)
    return {"sec": seconds, "nsec": nanoseconds}


def _vector(point: Sequence[float]) -> dict[str, float]:
    x, y, z = (round(float(v), 3) for v in point)  # 1 mm: finer than the 3D panel shows
    return {"x": x, "y": y, "z": z}


def _color(rgba: tuple[float, float, float, float]) -> dict[str, float]:
    r, g, b, a = rgba
    return {"r": r, "g": g, "b": b, "a": a}


def _pose_at(point: Sequence[float]) -> dict[str, Any]:
    return {"position": _vector(point), "orientation": dict(_IDENTITY_POSE["orientation"])}


def _sphere(center: Sequence[float], diameter: float, rgba: tuple[float, float, float, float]) -> dict[str, Any]:
    return {"pose": _pose_at(center), "size": _vector((diameter, diameter, diameter)), "color": _color(rgba)}


def _path(points: np.ndarray) -> dict[str, Any]:
    return {
        "type": LINE_STRIP,
        "pose": _IDENTITY_POSE,
        "thickness": PATH_THICKNESS,
        "scale_invariant": False,
        "points": [_vector(p) for p in points],
        "color": _color(PATH),
        "colors": [],
        "indices": [],
    }


def _entity(
    entity_id: str,
    log_time_ns: int,
    metadata: dict[str, Any],
    spheres: Iterable[dict[str, Any]] = (),
    lines: Iterable[dict[str, Any]] = (),
    cubes: Iterable[dict[str, Any]] = (),
) -> dict[str, Any]:
    """A SceneEntity with every field the schema requires (empty where unused)."""
    return {
        "timestamp": _time(log_time_ns),
        "frame_id": FRAME,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},  # until replaced by the next message's entity of this id
        "frame_locked": False,
        "metadata": [{"key": k, "value": str(v)} for k, v in metadata.items()],
        "arrows": [],
        "cubes": list(cubes),
        "spheres": list(spheres),
        "cylinders": [],
        "lines": list(lines),
        "triangles": [],
        "texts": [],
        "models": [],
    }


def _table(log_time_ns: int) -> dict[str, Any]:
    cube = {"pose": _pose_at(TABLE_CENTER), "size": _vector(TABLE_SIZE), "color": _color(TABLE)}
    return _entity("table", log_time_ns, {}, cubes=[cube])


def _reach_entity(
    entity_id: str, log_time_ns: int, grip: np.ndarray, goal: np.ndarray, reached: bool, metadata: dict[str, Any]
) -> dict[str, Any]:
    """The goal ball (green if the grip got into it at some step, red if not), the grip's
    path and its final position."""
    spheres = [_sphere(goal, SUCCESS_DIAMETER, REACHED if reached else MISSED), _sphere(grip[-1], GRIP_DIAMETER, PATH)]
    return _entity(entity_id, log_time_ns, metadata, spheres=spheres, lines=[_path(grip)])


def evaluation_scene(result: EvalResult, log_time_ns: int) -> dict[str, Any]:
    """One evaluation: every goal's episode as entity `goal <i>`, and the table."""
    entities = [_table(log_time_ns)]
    for episode in result.trajectories:
        metadata = {
            "step": result.step,
            "goal_index": episode.goal_index,
            "success": episode.success,
            "reached": episode.reached,
            "return": episode.ret,
            "final_distance": round(episode.final_distance, 4),
        }
        entities.append(
            _reach_entity(f"goal {episode.goal_index}", log_time_ns, episode.grip, episode.goal, episode.reached, metadata)
        )
    return {"deletions": [], "entities": entities}
