"""Tools for a plugin author's tests: a contract check, a smoke run and synthetic logs.

Not part of the runtime: no module outside `reachbench.testing` imports it.

```python
from reachbench.testing import check_algorithm, smoke_run

def test_my_algo(tmp_path):
    check_algorithm("my-algo")
    log = smoke_run("my-algo", tmp_path, steps=60)
    assert log.summary["real_steps"] == 60
```
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from reachbench.core.algorithm import Algorithm
from reachbench.core.algorithm_registry import load_algorithm
from reachbench.core.config import resolve_run_config
from reachbench.execution.single_run import execute_run
from reachbench.runlog.reader import RunLog, read_run

__all__ = ["check_algorithm", "smoke_run"]


def check_algorithm(name: str) -> type[Algorithm]:
    """The class registered as `name`, after the checks the registry makes of every plugin
    (an `Algorithm` subclass, nothing abstract left, a `Config` of its own) and those a
    suite relies on: every config field has a default, and the defaults validate."""
    algorithm = load_algorithm(name)
    required = [key for key, field in algorithm.Config.flat_fields().items() if field.is_required()]
    assert not required, f"{name}: config fields without a default: {', '.join(required)}"
    algorithm.Config()
    return algorithm


def smoke_run(
    name: str,
    results_dir: Path,
    *,
    params: dict[str, Any] | None = None,
    steps: int = 60,
    horizon: int = 20,
    evaluation: dict[str, Any] | None = None,
    seed: int = 0,
) -> RunLog:
    """Run `name` through the real protocol for `steps` real steps (MuJoCo FetchReach with
    `horizon`-step episodes) and read back its log, written under `results_dir`."""
    config = resolve_run_config(
        name,
        params or {},
        {"horizon": horizon},
        seed,
        {"steps": steps},
        evaluation or {"every": steps // 3, "episodes": 3},
    )
    return read_run(execute_run(config, Path(results_dir), checkpoint_every=None))
