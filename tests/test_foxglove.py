"""The `/foxglove/evaluation` channel: Foxglove's own `foxglove.SceneUpdate` schema, JSON,
one message per evaluation drawing every goal's grip path, read with the stock MCAP reader."""

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

import reachbench.runlog
from reachbench.core.config import resolve_run_config
from reachbench.execution.single_run import execute_run

# Verbatim from the npm package @foxglove/schemas 2.1.0 (see reachbench/runlog/data/SOURCE.md).
PUBLISHED = json.loads((Path(reachbench.runlog.__file__).parent / "data" / "foxglove.SceneUpdate.json").read_text())
EVAL_GOALS = 3


@pytest.fixture(scope="module")
def oracle_log(tmp_path_factory):
    """A real short run: the oracle, 100 steps of 20-step episodes, evaluated every 50 steps."""
    config = resolve_run_config("oracle", {}, {"horizon": 20}, 0, {"steps": 100}, {"every": 50, "episodes": EVAL_GOALS})
    return execute_run(config, tmp_path_factory.mktemp("results"))


def _read(path):
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        channels = {c.topic: (c, summary.schemas[c.schema_id]) for c in summary.channels.values()}
        messages = [(channel.topic, message) for _, channel, message in reader.iter_messages()]
    return channels, messages


def test_stock_reader_lists_the_foxglove_topic_with_foxglove_schema(oracle_log):
    channels, _ = _read(oracle_log)
    names = {topic: schema.name for topic, (_, schema) in channels.items()}
    assert names == {
        "/episodes": "reachbench.Episode",
        "/evaluations": "reachbench.Evaluation",
        "/evaluation_episodes": "reachbench.EvaluationEpisode",
        "/losses": "reachbench.Record",
        "/model": "reachbench.Record",
        "/foxglove/evaluation": "foxglove.SceneUpdate",
    }
    channel, schema = channels["/foxglove/evaluation"]
    assert (channel.message_encoding, schema.encoding) == ("json", "jsonschema")
    assert json.loads(schema.data) == PUBLISHED  # the schema as Foxglove publishes it


def test_every_foxglove_message_validates_against_the_published_schema(oracle_log):
    jsonschema.Draft202012Validator.check_schema(PUBLISHED)
    validator = jsonschema.Draft202012Validator(PUBLISHED)
    _, messages = _read(oracle_log)
    scenes = [json.loads(m.data) for topic, m in messages if topic == "/foxglove/evaluation"]
    assert len(scenes) == 3  # the evaluations at steps 0, 50 and 100
    for scene in scenes:
        validator.validate(scene)
    # The validator is not vacuous: an entity without its required `frame_id` fails.
    broken = json.loads(json.dumps(scenes[0]))
    del broken["entities"][1]["frame_id"]
    with pytest.raises(jsonschema.ValidationError, match="frame_id"):
        validator.validate(broken)


def test_scenes_draw_every_evaluations_paths_at_its_log_time(oracle_log):
    _, messages = _read(oracle_log)
    evaluations = [(m.log_time, json.loads(m.data)) for t, m in messages if t == "/evaluations"]
    final_paths = [json.loads(m.data) for t, m in messages if t == "/evaluation_episodes"]
    scenes = [(m.log_time, json.loads(m.data)) for t, m in messages if t == "/foxglove/evaluation"]
    assert [time for time, _ in scenes] == [time for time, _ in evaluations]
    for (log_time, scene), (_, evaluation) in zip(scenes, evaluations):
        entities = {e["id"]: e for e in scene["entities"]}
        assert sorted(entities) == ["goal 0", "goal 1", "goal 2", "table"]
        for entity in scene["entities"]:
            assert entity["frame_id"] == "world"
            assert entity["timestamp"]["sec"] * 10**9 + entity["timestamp"]["nsec"] == log_time
        for index in range(EVAL_GOALS):
            entity = entities[f"goal {index}"]
            path = entity["lines"][0]["points"]
            goal_ball, grip_ball = entity["spheres"]
            assert len(path) == 21 and grip_ball["pose"]["position"] == path[-1]
            assert goal_ball["size"]["x"] == pytest.approx(0.1)  # the success radius, 5 cm
            assert goal_ball["color"]["g"] > goal_ball["color"]["r"]  # green: the oracle reaches every goal
            assert {"key": "step", "value": str(evaluation["step"])} in entity["metadata"]
    # The last scene draws the paths and goals the log records as data, to the millimetre.
    last = {e["id"]: e for e in scenes[-1][1]["entities"]}
    for episode in final_paths:
        entity = last[f"goal {episode['goal_index']}"]
        path = entity["lines"][0]["points"]
        np.testing.assert_allclose([[p["x"], p["y"], p["z"]] for p in path], episode["grip"], atol=6e-4)
        position = entity["spheres"][0]["pose"]["position"]
        np.testing.assert_allclose([position["x"], position["y"], position["z"]], episode["goal"], atol=6e-4)
