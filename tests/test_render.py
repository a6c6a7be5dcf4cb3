"""Rendered frames of a run's final evaluation: the recorded grip paths replayed in each
simulator, written as an animated GIF and a PNG filmstrip."""

import numpy as np
import pytest
from PIL import Image, ImageSequence

from reachbench.core.config import resolve_run_config
from reachbench.core.errors import ReachbenchError
from reachbench.execution.single_run import execute_run
from reachbench.render import RenderFailure, render_run, render_runs
from reachbench.render.frames import animation_steps, filmstrip_steps
from reachbench.runlog.writer import RunLogWriter

WIDTH, HEIGHT, HORIZON, STRIDE, GOALS, COLUMNS = 80, 60, 10, 2, 2, 3


def _frames(path):
    with Image.open(path) as gif:
        return [np.asarray(frame.convert("RGB"), dtype=np.int16) for frame in ImageSequence.Iterator(gif)]


def _red_pixels(frame):
    """Pixels of the goal marker (a red ball in both simulators)."""
    r, g, b = frame[..., 0], frame[..., 1], frame[..., 2]
    return int(np.sum((r > 120) & (r > 2 * g) & (r > 2 * b)))


@pytest.mark.slow
@pytest.mark.render
@pytest.mark.parametrize("sim", ["mujoco", "pybullet"])
def test_a_short_oracle_run_renders_its_final_evaluation(sim, tmp_path):
    config = resolve_run_config(
        "oracle", {}, {"sim": sim, "horizon": HORIZON}, 0, {"steps": 2 * HORIZON}, {"every": 0, "episodes": GOALS}
    )
    log = execute_run(config, tmp_path / "results")
    unevaluated = RunLogWriter(tmp_path / "old", config, {}).finish({})  # a log without evaluation paths
    rendering, missing, old = render_runs(
        [log, tmp_path / "missing.mcap", unevaluated],
        tmp_path / "render",
        episodes=GOALS,
        stride=STRIDE,
        width=WIDTH,
        height=HEIGHT,
        columns=COLUMNS,
    )
    assert missing == RenderFailure(tmp_path / "missing.mcap", f"{tmp_path / 'missing.mcap'}: no such run log")
    assert isinstance(old, RenderFailure) and f"{unevaluated}: has no /evaluation_episodes" in old.reason
    assert rendering.log == log and rendering.run_id == config.run_id

    per_episode = len(animation_steps(HORIZON, STRIDE))  # steps 0, 2, ..., 10
    assert per_episode == 6 and rendering.frames == GOALS * per_episode
    assert rendering.sim == sim and rendering.goals == [0, 1] and rendering.reached == [True, True]
    # The arm was put where the log says the grip was (MuJoCo settles to 1 mm; IK is exact).
    assert rendering.replay_error < 2e-3
    frames = _frames(rendering.animation)
    assert len(frames) == rendering.frames and all(f.shape == (HEIGHT, WIDTH, 3) for f in frames)
    for episode in range(GOALS):
        shown = frames[episode * per_episode : (episode + 1) * per_episode]
        changes = [np.abs(b - a).mean() for a, b in zip(shown, shown[1:])]
        assert sum(c > 0 for c in changes) >= 3  # the picture changes over the episode...
        assert np.abs(shown[-1] - shown[0]).mean() > 1.0  # ...and the arm ends elsewhere than it started
        assert _red_pixels(shown[0]) >= 4  # the goal marker is drawn (the grip has not reached it yet)
    with Image.open(rendering.filmstrip) as strip:
        assert strip.format == "PNG"
        across = max(len(steps) for steps in rendering.filmstrip_steps)
        assert across >= 2 and all(steps[0] == 0 and steps[-1] == HORIZON for steps in rendering.filmstrip_steps)
        assert strip.size == rendering.filmstrip_size == (across * (WIDTH + 2) - 2, GOALS * (HEIGHT + 2) - 2)
        sheet = np.asarray(strip.convert("RGB"), dtype=np.int16)
    for row in range(GOALS):  # each row starts with the reset frame of its episode
        first_tile = sheet[row * (HEIGHT + 2) : row * (HEIGHT + 2) + HEIGHT, :WIDTH]
        assert _red_pixels(first_tile) >= 4


def test_animation_steps_end_on_the_last_step():
    assert animation_steps(10, 3) == [0, 3, 6, 9, 10] and animation_steps(4, 2) == [0, 2, 4]


def test_filmstrip_steps_follow_the_approach_not_the_clock():
    # Reaches in 4 steps of 3 cm, then holds (with 1 mm jitter) for the rest of 20 steps.
    approach = [[0.03 * min(t, 4), 0.0, 0.0] for t in range(21)]
    jitter = [[0.0, 0.001 * (t % 2), 0.0] if t > 4 else [0.0, 0.0, 0.0] for t in range(21)]
    grip = np.asarray(approach) + np.asarray(jitter)
    assert filmstrip_steps(grip, 5) == [0, 1, 2, 3, 20]  # a quarter of the way per column, then the end
    assert filmstrip_steps(np.zeros((11, 3)), 3) == [0, 5, 10]  # never moved: even in time
    assert filmstrip_steps(grip, 1) == [0, 20]


@pytest.mark.slow
def test_a_missing_log_is_named(tmp_path):
    with pytest.raises(ReachbenchError, match="nope.mcap: no such run log"):
        render_run(tmp_path / "nope.mcap", tmp_path)
