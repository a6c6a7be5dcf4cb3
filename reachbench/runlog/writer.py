"""Writing one run's MCAP log: zstd chunks, one message per episode, schemas embedded.

Each evaluation writes its summary and one Foxglove `SceneUpdate` drawing every goal's
grip path at the same log time; the last evaluation's paths are also written as data,
one message per goal.

Its files (the partial file, its publication, the progress file beside it) are
`reachbench.runlog.files`'. The progress file says how far the run is (`status` reads it):
the partial MCAP file cannot, since its messages wait in a compressed chunk that is written
out only when full.

For the same reason a run's snapshot cannot point into the partial file: the writer keeps
every message it has written (their encoded bytes, a few MB for a paper run), `state_dict`
hands them to the snapshot, and a writer built with `resume=` writes them again, with
their original log times, into a fresh partial file.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mcap.writer import CompressionType, Writer

from reachbench.runlog.files import (
    ProgressFile,
    log_path,
    partial_path_for,
    progress_path_for,
    publish,
    remove_stale_partials,
)
from reachbench.runlog.foxglove import evaluation_scene
from reachbench.runlog.schema import CHANNELS, EVALUATION_EPISODES, FOXGLOVE_EVALUATION, RUN_METADATA, SUMMARY_METADATA

if TYPE_CHECKING:
    from reachbench.core.config import RunConfig
    from reachbench.core.contract import EpisodeRecord, EvalResult
    from reachbench.core.protocol import RealStepRecorder


def _json(payload: Any) -> bytes:
    return json.dumps(payload, separators=(",", ":")).encode()


class RunLogWriter:
    """One run's log. With `resume` (a `state_dict()` of the writer of an earlier attempt of
    the same run), the log starts with everything that writer had written."""

    def __init__(
        self,
        results_dir: Path,
        config: RunConfig,
        provenance: dict[str, Any],
        resume: dict[str, Any] | None = None,
    ) -> None:
        self.final_path = log_path(results_dir, config.run_id)
        self.partial_path = partial_path_for(self.final_path)
        self.final_path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_partials(self.final_path.parent, config.run_id)
        self._stream = open(self.partial_path, "wb")
        self._progress = ProgressFile(progress_path_for(self.partial_path), config, resume and resume["progress"])
        self._writer = Writer(self._stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="reachbench", library="reachbench")
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self._messages: list[tuple[str, int, bytes]] = []
        self._last_evaluation: tuple[EvalResult, int] | None = None
        # An earlier attempt's provenance and start: the log describes the run, not its last attempt.
        self._provenance = resume["provenance"] if resume is not None else provenance
        self._started_at = resume["started_at"] if resume is not None else time.strftime("%Y-%m-%dT%H:%M:%S%z")
        # The real steps of the snapshots each attempt resumed from: the log says it was pieced together.
        self._resumed_from = [*resume["resumed_from"], resume["progress"]["real_steps"]] if resume is not None else []
        schema_ids: dict[str, int] = {}  # one schema record per schema, however many channels use it
        for topic, schema in CHANNELS.items():
            if schema["title"] not in schema_ids:
                schema_ids[schema["title"]] = self._writer.register_schema(
                    name=schema["title"], encoding="jsonschema", data=_json(schema)
                )
            schema_id = schema_ids[schema["title"]]
            self._channels[topic] = self._writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_id)
        self._writer.add_metadata(
            RUN_METADATA,
            {
                "run_id": config.run_id,
                "label": config.label(),
                "config": config.canonical_json(),
                "seed": str(config.seed),
                "algorithm": config.algorithm,
                "provenance": json.dumps(self._provenance, sort_keys=True),
                "started_at": self._started_at,
                **({"resumed_from_steps": json.dumps(self._resumed_from)} if self._resumed_from else {}),
            },
        )
        if resume is not None:
            for topic, log_time, data in resume["messages"]:
                self._write(topic, log_time, data)
            self._last_evaluation = resume["last_evaluation"]

    def state_dict(self) -> dict[str, Any]:
        """What a writer needs to go on from here in another process (see `resume`)."""
        return {
            "messages": list(self._messages),
            "last_evaluation": self._last_evaluation,
            "provenance": self._provenance,
            "started_at": self._started_at,
            "progress": self._progress.state_dict(),
            "resumed_from": list(self._resumed_from),
        }

    def _add(self, topic: str, payload: dict[str, Any], log_time: int | None = None) -> None:
        self._write(topic, time.time_ns() if log_time is None else log_time, _json(payload))

    def _write(self, topic: str, log_time: int, data: bytes) -> None:
        self._writer.add_message(
            channel_id=self._channels[topic],
            log_time=log_time,
            publish_time=log_time,
            data=data,
            sequence=self._sequence,
        )
        self._messages.append((topic, log_time, data))
        self._sequence += 1

    def episode(self, record: EpisodeRecord) -> None:
        self._add(
            "/episodes",
            {
                "index": record.index,
                "actor": record.actor,
                "start_step": record.start_step,
                "end_step": record.end_step,
                "length": record.length,
                "return": record.ret,
                "success": record.success,
                "reached": record.reached,
                "final_distance": record.final_distance,
                "complete": record.complete,
                "grip": record.grip.round(5).tolist(),
                "goal": record.goal.round(5).tolist(),
            },
        )
        self._progress.episode(record.index, record.end_step)

    def evaluation(self, result: EvalResult) -> None:
        """The evaluation's summary and its Foxglove scene (every goal's grip path), at one
        log time. The paths as data go to `/evaluation_episodes` for the last evaluation
        only, when the log is finished: for every evaluation they would add as much again
        as the scenes (a TD3 + HER run of 10,000 steps: 251 KB of log, +108 KB of scenes,
        +108 KB more for every evaluation's paths)."""
        now = time.time_ns()
        self._add(
            "/evaluations",
            {
                "step": result.step,
                "episodes": result.episodes,
                "success_rate": result.success_rate,
                "mean_return": result.mean_return,
                "mean_final_distance": result.mean_final_distance,
                "successes": result.successes,
                "reached_rate": result.reached_rate,
                "reached": result.reached,
            },
            now,
        )
        self._add(FOXGLOVE_EVALUATION, evaluation_scene(result, now), now)
        self._last_evaluation = (result, now)
        self._progress.evaluation(result.step, result.success_rate)

    def _evaluation_episodes(self, result: EvalResult, log_time: int) -> None:
        for episode in result.trajectories:
            self._add(
                EVALUATION_EPISODES,
                {
                    "step": result.step,
                    "goal_index": episode.goal_index,
                    "return": episode.ret,
                    "success": episode.success,
                    "reached": episode.reached,
                    "final_distance": episode.final_distance,
                    # 0.1 mm (the success radius is 50 mm); 5 digits would make these ~20% larger.
                    "grip": episode.grip.round(4).tolist(),
                    "goal": episode.goal.round(4).tolist(),
                },
                log_time,
            )

    def record(self, topic: str, step: int, virtual_steps: int, values: dict[str, float]) -> None:
        self._add(topic, {"step": step, "virtual_steps": virtual_steps, "values": values})

    def finish(self, summary: dict[str, Any]) -> Path:
        """Close the file and give it its finished name, unless another process finished
        the same run first: a finished log is never replaced."""
        if self._last_evaluation is not None:  # the final policy's evaluation
            self._evaluation_episodes(*self._last_evaluation)
        self._writer.add_metadata(SUMMARY_METADATA, {k: json.dumps(v) for k, v in summary.items()})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        final = publish(self.partial_path, self.final_path)
        self._progress.remove()
        return final

    def abort(self) -> None:
        """Drop the partial file of a run that raised."""
        if not self._stream.closed:
            self._stream.close()
        self.partial_path.unlink(missing_ok=True)
        self._progress.remove()


class TrainingLog:
    """What an algorithm may write: per-update scalars, stamped with the real-step count."""

    def __init__(self, writer: RunLogWriter, recorder: RealStepRecorder) -> None:
        self._writer = writer
        self._recorder = recorder

    def losses(self, **values: float) -> None:
        self._put("/losses", values)

    def model(self, **values: float) -> None:
        """Dynamics-model training records (training curve, validation error, gate)."""
        self._put("/model", values)

    def _put(self, topic: str, values: dict[str, float]) -> None:
        clean = {k: float(v) for k, v in values.items()}
        self._writer.record(topic, self._recorder.real_steps, self._recorder.virtual_steps, clean)
