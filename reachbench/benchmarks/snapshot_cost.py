"""What a snapshot costs at paper settings: its size, its write time, and the overhead at
the default period (`--checkpoint-every 5m`).

Each paper row's algorithm is built at its paper settings (defaults plus the suite's
params, 100-step episodes) with its buffers filled to where a paper run has them late in
its budget: synthetic transitions, since filling them by training would take the run's
own hours, and a snapshot's size and write time depend on how much it holds, not on the
values. The snapshot written is the one a run writes: the algorithm's state, the recorder
and the 20 evaluation envs, the global generators and the log so far (as many episode
messages as the run would have logged). The overhead is the write time over the default
period: a run writes at most one snapshot per 5 minutes.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from reachbench.benchmarks.common import Row, format_table
from reachbench.core.algorithm_registry import load_algorithm
from reachbench.core.protocol import Evaluator, RealStepRecorder
from reachbench.envs import EnvSpec, make_env
from reachbench.execution.checkpoint import DEFAULT_CHECKPOINT_EVERY, global_rng_state
from reachbench.store.snapshot import write_snapshot

HORIZON = 100
EPISODE_MESSAGE = b"x" * 6_000  # an episode's JSON message: 101 grip and goal points, 5 digits
REPEATS = 3


class _Log:
    def losses(self, **_: float) -> None: ...
    def model(self, **_: float) -> None: ...


def _fill_replay(replay: Any, steps: int) -> None:
    rng = np.random.default_rng(0)
    n = min(steps, replay.capacity)
    for values in replay._data.values():
        values[:n] = rng.standard_normal((n, values.shape[1]))
    replay._episode[:n] = np.arange(n) // HORIZON
    replay._t[:n] = np.arange(n) % HORIZON
    replay._lengths = [HORIZON] * (n // HORIZON)
    replay._next, replay.size = n % replay.capacity, n


def _fill_data(data: Any, steps: int) -> None:
    rng = np.random.default_rng(1)
    state = data.state_dict()
    data.load_state_dict(
        {
            "obs": rng.standard_normal((steps, data.obs_dim)).astype(np.float32),
            "act": rng.standard_normal((steps, data.act_dim)).astype(np.float32),
            "next": rng.standard_normal((steps, data.obs_dim)).astype(np.float32),
            "val": rng.random(steps) < 0.1,
            "capacity": 1 << int(np.ceil(np.log2(max(steps, 1024)))),
            "rng": state["rng"],
        }
    )


def _fill_sb3(algo: Any, steps: int) -> None:
    buffer = algo.model.replay_buffer
    rng = np.random.default_rng(2)
    n = min(steps, buffer.buffer_size)
    for store in (buffer.observations, buffer.next_observations):
        for values in store.values():
            values[:n] = rng.standard_normal(values[:n].shape)
    buffer.actions[:n] = rng.uniform(-1, 1, buffer.actions[:n].shape)
    buffer.rewards[:n] = -1.0
    buffer.pos = n % buffer.buffer_size
    buffer.full = n == buffer.buffer_size
    if hasattr(buffer, "ep_start"):
        buffer.ep_start[:n, 0] = (np.arange(n) // HORIZON) * HORIZON
        buffer.ep_length[:n, 0] = HORIZON


def _model_based(algo: Any, steps: int, virtual: int = 0) -> None:
    _fill_data(algo.data, steps)
    if hasattr(algo, "agent"):
        _fill_replay(algo.agent.replay, virtual or steps)


# (row, algorithm, params, real steps its buffers hold, episodes logged, filler)
ROWS: list[tuple[str, str, dict[str, Any], int, int, Callable[[Any, int], None]]] = [
    ("td3 + HER (fig2/3: 300 episodes)", "td3", {"her": True}, 30_000, 300, _fill_sb3),
    ("mf-td3 + HER (400 episodes)", "mf-td3", {"her": True}, 40_000, 400, lambda a, s: _fill_replay(a.agent.replay, s)),
    (
        "mbmf-mpc, Alg. 2 (fig5: 400 episodes)",
        "mbmf-mpc",
        {"task": "reach-next", "virtual_updates": 2},
        40_000,
        400,
        _model_based,
    ),
    ("mbmf-mppi, Alg. 3 (400 episodes)", "mbmf-mppi", {}, 40_000, 400, _model_based),
    (
        "virtual (fig7: 400 MPC episodes, 4 virtual each)",
        "virtual",
        {"task": "reach-next"},
        40_000,
        400,
        lambda a, s: _model_based(a, s, virtual=4 * s),
    ),
    ("mpc (fig7: 400 episodes)", "mpc", {"task": "reach-next"}, 40_000, 400, _model_based),
    (
        "planner-bench (fig8: 2,000 data steps)",
        "planner-bench",
        {},
        2_000,
        20,
        lambda a, s: (_fill_data(a.data, s), _fill_replay(a.replay, s)),
    ),
]


def measure(
    row: str, name: str, params: dict[str, Any], steps: int, episodes: int, fill: Callable[[Any, int], None], scratch: Path
) -> dict[str, Any]:
    spec = EnvSpec(reward="dense", horizon=HORIZON)
    cls = load_algorithm(name)
    recorder = RealStepRecorder(make_env(spec), steps, lambda _: None, actor=cls.default_actor)
    recorder.reset(seed=0)
    algo = cls(cls.Config.model_validate(params), recorder, 0, _Log())
    fill(algo, steps)
    evaluator = Evaluator(spec, 20, 0)
    seconds, size = [], 0
    for _ in range(REPEATS):
        started = time.perf_counter()
        state = {
            "algorithm": algo.state_dict(),
            "recorder": recorder.state_dict(),
            "evaluator": evaluator.state_dict(),
            "writer": {"messages": [("/episodes", 0, EPISODE_MESSAGE)] * episodes},
            "rng": global_rng_state(),
        }
        size = write_snapshot(scratch / f"{name}.snapshot", {"run_id": name}, state)
        seconds.append(time.perf_counter() - started)
    evaluator.close()
    recorder.close()
    write = float(np.median(seconds))
    return {"row": row, "mb": size / 1e6, "write_s": write, "overhead": write / DEFAULT_CHECKPOINT_EVERY}


def run() -> list[Row]:
    rows = []
    with tempfile.TemporaryDirectory(prefix="reachbench-snapshot-cost-") as scratch:
        for spec in ROWS:
            figures = measure(*spec, Path(scratch))
            rows.append(Row("snapshot_cost", f"{figures['row']}: size", figures["mb"], "MB"))
            rows.append(Row("snapshot_cost", f"{figures['row']}: write", figures["write_s"], "s", "median of 3, fsync included"))
            rows.append(Row("snapshot_cost", f"{figures['row']}: overhead at 5m", 100 * figures["overhead"], "%"))
    return rows


if __name__ == "__main__":
    print(format_table(run()))
    sys.exit(0)
