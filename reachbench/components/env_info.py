"""What an algorithm reads off the real env the harness gives it."""

from __future__ import annotations

from typing import Any


def episode_limit(env: Any) -> int:
    """The real env's step limit, from its spec or the harness's TimeLimit wrapper."""
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    steps = getattr(spec, "max_episode_steps", None)
    # The harness builds every env with a TimeLimit; find it if `spec` does not say.
    while steps is None and hasattr(env, "env"):
        steps = getattr(env, "_max_episode_steps", None)
        env = env.env
    if steps is None:
        raise ValueError("the real env has no step limit (TimeLimit)")
    return int(steps)
