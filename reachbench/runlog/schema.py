"""Channels and JSON schemas of a run log. Every file carries these, so it reads back
without this code."""

from __future__ import annotations

import json
from importlib.resources import files
from typing import Any

# Foxglove's `foxglove.SceneUpdate` JSON Schema, verbatim as Foxglove publishes it (data/SOURCE.md):
# logs embed it so that Foxglove, which knows its well-known schemas by name, and any JSON
# Schema validator read the `/foxglove/*` channels without this code.
SCENE_UPDATE_SCHEMA: dict[str, Any] = json.loads(
    files("reachbench.runlog").joinpath("data", "foxglove.SceneUpdate.json").read_text(encoding="utf-8")
)

_ARRAY_3D = {
    "type": "array",
    "description": "one [x, y, z] per recorded state, the reset state first",
    "items": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
}

EPISODE_SCHEMA: dict[str, Any] = {
    "title": "reachbench.Episode",
    "type": "object",
    "properties": {
        "index": {"type": "integer", "description": "episode number in the run, from 0"},
        "actor": {"type": "string", "description": "which actor acted (td3, mpc, ...)"},
        "start_step": {"type": "integer", "description": "real steps before the episode"},
        "end_step": {"type": "integer", "description": "real steps after the episode"},
        "length": {"type": "integer"},
        "return": {"type": "number"},
        "success": {"type": "boolean", "description": "is_success at the last step"},
        "reached": {"type": "boolean", "description": "is_success at some step (the paper's sparse criterion, section 4.3.4)"},
        "final_distance": {"type": "number", "description": "grip-goal distance at the end, m"},
        "complete": {"type": "boolean", "description": "false: cut off by the end of the budget"},
        "grip": _ARRAY_3D,
        "goal": _ARRAY_3D,
    },
    "required": ["index", "actor", "start_step", "end_step", "length", "return", "success"],
}

EVALUATION_SCHEMA: dict[str, Any] = {
    "title": "reachbench.Evaluation",
    "type": "object",
    "properties": {
        "step": {"type": "integer", "description": "real steps when evaluated"},
        "episodes": {"type": "integer", "description": "training episodes finished by then"},
        "success_rate": {"type": "number"},
        "mean_return": {"type": "number"},
        "mean_final_distance": {"type": "number"},
        "successes": {"type": "array", "items": {"type": "boolean"}, "description": "per evaluation goal, at the last step"},
        "reached_rate": {"type": "number", "description": "share of goals reached at some step (section 4.3.4)"},
        "reached": {"type": "array", "items": {"type": "boolean"}, "description": "per evaluation goal, at some step"},
    },
    "required": ["step", "success_rate", "mean_return"],
}

EVALUATION_EPISODE_SCHEMA: dict[str, Any] = {
    "title": "reachbench.EvaluationEpisode",
    "type": "object",
    "description": "one goal's episode of the run's last evaluation (its final policy), at that evaluation's log time",
    "properties": {
        "step": {"type": "integer", "description": "real steps when evaluated (the /evaluations message's step)"},
        "goal_index": {"type": "integer", "description": "which evaluation goal, from 0 (the same goals at every evaluation)"},
        "return": {"type": "number"},
        "success": {"type": "boolean", "description": "is_success at the last step"},
        "reached": {"type": "boolean", "description": "is_success at some step (section 4.3.4)"},
        "final_distance": {"type": "number", "description": "grip-goal distance at the end, m"},
        "grip": _ARRAY_3D,
        "goal": {
            "type": "array",
            "items": {"type": "number"},
            "minItems": 3,
            "maxItems": 3,
            "description": "[x, y, z], fixed for the episode",
        },
    },
    "required": ["step", "goal_index", "return", "success", "reached", "final_distance", "grip", "goal"],
}

RECORD_SCHEMA: dict[str, Any] = {
    "title": "reachbench.Record",
    "type": "object",
    "description": "named scalar values at a real step (losses, model errors, ...)",
    "properties": {
        "step": {"type": "integer", "description": "real steps when recorded"},
        "virtual_steps": {"type": "integer"},
        "values": {"type": "object", "additionalProperties": {"type": "number"}},
    },
    "required": ["step", "values"],
}

EVALUATION_EPISODES = "/evaluation_episodes"
# Foxglove's well-known schema, JSON-encoded: its 3D panel draws these (see reachbench.runlog.foxglove).
FOXGLOVE_EVALUATION = "/foxglove/evaluation"

CHANNELS: dict[str, dict[str, Any]] = {
    "/episodes": EPISODE_SCHEMA,
    "/evaluations": EVALUATION_SCHEMA,
    EVALUATION_EPISODES: EVALUATION_EPISODE_SCHEMA,
    "/losses": RECORD_SCHEMA,
    "/model": RECORD_SCHEMA,
    FOXGLOVE_EVALUATION: SCENE_UPDATE_SCHEMA,
}

RUN_METADATA = "run"
SUMMARY_METADATA = "summary"
