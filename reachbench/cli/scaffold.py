"""`reachbench new-algorithm NAME`: a ready-to-install plugin package skeleton.

The skeleton registers through the `reachbench.algorithms` entry points, has a typed
config and a test that runs it through the harness; it passes that test as generated.
"""

from __future__ import annotations

import re
from pathlib import Path

from reachbench.core.algorithm_registry import available_names
from reachbench.core.errors import ReachbenchError

NAME_PATTERN = re.compile(r"^[a-z][a-z0-9]*(-[a-z0-9]+)*$")

_PYPROJECT = """[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "reachbench-{name}"
version = "0.1.0"
description = "The {name} algorithm as a reachbench plugin"
requires-python = ">=3.11"
dependencies = ["reachbench"]

[project.entry-points."reachbench.algorithms"]
{name} = "{module}.algorithm:{cls}"

[tool.setuptools.packages.find]
include = ["{module}*"]
"""

_ALGORITHM = '''"""The {name} algorithm for reachbench.

The harness gives the algorithm the real env (`self.env`: every step is counted, episodes
are logged, evaluation happens at fixed real-step marks), its validated config
(`self.config`), the run's seed (`self.seed`) and a training log (`self.log`). The algorithm
gives back `train` (its learning loop) and `predict` (a deterministic, batched policy).

This skeleton is a proportional controller with exploration noise: replace `train` and
`predict` with your algorithm.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from reachbench.api import Algorithm, AlgorithmConfig, Observation


class {cls}Config(AlgorithmConfig):
    """Typed config: unknown keys are errors; every field needs a default."""

    gain: float = Field(default=10.0, gt=0, description="action = clip(gain * (goal - grip))")
    exploration_noise: float = Field(default=0.1, ge=0, description="std of Gaussian noise while training")


class {cls}(Algorithm):
    """{name}: a goal-directed controller with exploration noise (a starting point)."""

    Config = {cls}Config
    default_actor = "{name}"

    def train(self, total_steps: int) -> None:
        rng = np.random.default_rng(self.seed)
        obs, _ = self.env.reset()
        for _ in range(total_steps):
            action = self.predict({{key: value[None] for key, value in obs.items()}})[0]
            action = np.clip(action + rng.normal(0.0, self.config.exploration_noise, size=action.shape), -1.0, 1.0)
            obs, _, terminated, truncated, _ = self.env.step(action.astype(np.float32))
            if terminated or truncated:
                obs, _ = self.env.reset()
        self.log.losses(final_noise=self.config.exploration_noise)

    def predict(self, observation: Observation) -> np.ndarray:
        delta = observation["desired_goal"] - observation["achieved_goal"]
        actions = np.zeros((delta.shape[0], 4), dtype=np.float32)
        actions[:, :3] = np.clip(self.config.gain * delta, -1.0, 1.0)
        return actions
'''

_TEST = """from reachbench.testing import check_algorithm, smoke_run

from {module}.algorithm import {cls}


def test_registered_through_the_entry_point():
    assert check_algorithm("{name}") is {cls}


def test_runs_through_the_harness(tmp_path):
    log = smoke_run("{name}", tmp_path, steps=60, horizon=20, evaluation={{"every": 20, "episodes": 3}})
    assert log.summary["real_steps"] == 60
    assert log.episodes["length"].tolist() == [20, 20, 20]
    assert set(log.episodes["actor"]) == {{"{name}"}}
    assert log.evaluations["success_rate"].iloc[-1] >= 0.9
"""

_README = """# reachbench-{name}

A reachbench algorithm plugin. Install it next to reachbench and it is listed by
`reachbench algorithms` and usable in suites as `{{name: {name}}}`:

```bash
pip install -e .
reachbench algorithms
pytest tests
```
"""


def write_plugin_skeleton(name: str, parent: Path) -> Path:
    """Write `parent/reachbench-<name>/` and return its path."""
    if not NAME_PATTERN.match(name):
        raise ReachbenchError(
            f"new-algorithm: invalid name {name!r} (lowercase letters and digits, words joined by '-', e.g. my-algo)"
        )
    if name in available_names():
        raise ReachbenchError(
            f"new-algorithm: an algorithm named '{name}' is already registered (see `reachbench algorithms`); choose another name"
        )
    module = "reachbench_" + name.replace("-", "_")
    cls = "".join(part.capitalize() for part in name.split("-"))
    root = Path(parent) / f"reachbench-{name}"
    if root.exists():
        raise ReachbenchError(f"new-algorithm: {root} already exists; choose another name or directory")
    values = {"name": name, "module": module, "cls": cls}
    files = {
        "pyproject.toml": _PYPROJECT,
        "README.md": _README,
        f"{module}/__init__.py": '"""The {name} reachbench plugin."""\n',
        f"{module}/algorithm.py": _ALGORITHM,
        f"tests/test_{module}.py": _TEST,
    }
    for relative, template in files.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(template.format(**values))
    return root
