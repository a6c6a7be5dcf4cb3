"""The run protocol the harness owns for every algorithm.

`RealStepRecorder` wraps the real env: it counts real steps, enforces the budget, records
every episode and fires the evaluation marks. `Evaluator` runs the current policy
deterministically on a fixed, seeded set of goals, identical for every algorithm that
runs with the same seed.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

# The record types are defined in `reachbench.core.contract` and re-exported here, where callers
# have always imported them.
from reachbench.core.contract import EpisodeRecord, EvalEpisode, EvalResult, Observation, RealEnv
from reachbench.core.env_state import capture_env, restore_env
from reachbench.core.errors import BudgetExhausted, ReachbenchError
from reachbench.envs import EnvSpec, goal_distance, make_env

__all__ = [
    "EpisodeRecord",
    "EvalEpisode",
    "EvalResult",
    "Evaluator",
    "Observation",
    "RealStepRecorder",
    "evaluation_seeds",
    "stack_observations",
]

# Spawn key that separates evaluation goals from the training env's stream.
_EVAL_STREAM = 0xE7A1


@dataclass
class _Trajectory:
    actor: str
    start_step: int
    grip: list[np.ndarray] = field(default_factory=list)
    goal: list[np.ndarray] = field(default_factory=list)
    ret: float = 0.0
    success: bool = False
    reached: bool = False

    @property
    def length(self) -> int:
        return len(self.grip) - 1


class RealStepRecorder(RealEnv):
    """Counts and records every real env step; nothing an algorithm does bypasses it.

    :param budget_steps: a step past this many raises `BudgetExhausted`
    :param budget_episodes: likewise, a step once this many episodes have finished
    :param on_episode: receives each finished episode (also one cut short by `reset`)
    :param actor: label of the actor whose episodes are recorded; algorithms with
        several actors (MPC and TD3, say) set `recorder.actor` before each episode
    """

    def __init__(
        self,
        env: gym.Env,
        budget_steps: int,
        on_episode: Callable[[EpisodeRecord], None],
        actor: str = "policy",
        budget_episodes: int | None = None,
    ) -> None:
        super().__init__(env)
        self.budget_steps = budget_steps
        self.budget_episodes = budget_episodes
        self.real_steps = 0
        self.virtual_steps = 0
        self.episodes = 0
        self.actor = actor
        self._on_episode = on_episode
        self._marks: list[tuple[int, Callable[[int], None]]] = []
        self._step_hooks: list[Callable[[int], None]] = []
        self._trajectory: _Trajectory | None = None

    def every(self, period: int, hook: Callable[[int], None]) -> None:
        """Call `hook(real_steps)` after each step that completes a multiple of `period`."""
        if period > 0:
            self._marks.append((period, hook))

    def on_step(self, hook: Callable[[int], None]) -> None:
        self._step_hooks.append(hook)

    def count_virtual(self, steps: int) -> None:
        """Model-generated steps are counted apart and never as real ones."""
        self.virtual_steps += steps

    @property
    def budget_left(self) -> int:
        return self.budget_steps - self.real_steps

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        self.finish_episode(complete=True)
        obs, info = self.env.reset(**kwargs)
        self._trajectory = _Trajectory(actor=self.actor, start_step=self.real_steps)
        self._append(obs)
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], SupportsFloat, bool, bool, dict[str, Any]]:
        if self.real_steps >= self.budget_steps:
            raise BudgetExhausted(f"budget of {self.budget_steps} real steps is spent")
        if self.budget_episodes is not None and self.episodes >= self.budget_episodes:
            raise BudgetExhausted(f"budget of {self.budget_episodes} episodes is spent")
        if np.shape(action) != self.action_space.shape:
            raise ReachbenchError(f"action of shape {np.shape(action)} given to the env; expected {self.action_space.shape}")
        if self._trajectory is None:
            raise ReachbenchError("env.step() called before env.reset()")
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.real_steps += 1
        self._trajectory.ret += float(reward)
        self._trajectory.success = bool(info.get("is_success", False))
        self._trajectory.reached = self._trajectory.reached or self._trajectory.success
        self._append(obs)
        if terminated or truncated:
            self.finish_episode(complete=True)
        for hook in self._step_hooks:
            hook(self.real_steps)
        for period, hook in self._marks:
            if self.real_steps % period == 0:
                hook(self.real_steps)
        return obs, reward, terminated, truncated, info

    def state_dict(self) -> dict[str, Any]:
        """The counters, the episode in progress and the env's state (for a snapshot)."""
        return {
            "real_steps": self.real_steps,
            "virtual_steps": self.virtual_steps,
            "episodes": self.episodes,
            "actor": self.actor,
            "trajectory": copy.deepcopy(self._trajectory),
            "env": capture_env(self.env),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.real_steps, self.virtual_steps = state["real_steps"], state["virtual_steps"]
        self.episodes, self.actor = state["episodes"], state["actor"]
        self._trajectory = copy.deepcopy(state["trajectory"])
        restore_env(self.env, state["env"])

    def finish_episode(self, complete: bool) -> None:
        """Record the episode in progress, if it has any step; `complete=False` marks one
        cut off by the end of the budget."""
        trajectory, self._trajectory = self._trajectory, None
        if trajectory is None or trajectory.length == 0:
            return
        grip = np.asarray(trajectory.grip, dtype=np.float32)
        goal = np.asarray(trajectory.goal, dtype=np.float32)
        record = EpisodeRecord(
            index=self.episodes,
            actor=trajectory.actor,
            start_step=trajectory.start_step,
            end_step=self.real_steps,
            length=trajectory.length,
            ret=trajectory.ret,
            success=trajectory.success,
            reached=trajectory.reached,
            final_distance=float(goal_distance(grip[-1], goal[-1])),
            complete=complete,
            grip=grip,
            goal=goal,
        )
        self.episodes += 1
        self._on_episode(record)

    def _append(self, obs: dict[str, np.ndarray]) -> None:
        assert self._trajectory is not None
        self._trajectory.grip.append(np.asarray(obs["achieved_goal"], dtype=np.float64).copy())
        self._trajectory.goal.append(np.asarray(obs["desired_goal"], dtype=np.float64).copy())


def evaluation_seeds(seed: int, count: int) -> list[int]:
    """The evaluation goals' reset seeds: a pure function of the run seed."""
    state = np.random.SeedSequence(entropy=seed, spawn_key=(_EVAL_STREAM,)).generate_state(count)
    return [int(s) for s in state]


def stack_observations(observations: list[dict[str, np.ndarray]]) -> Observation:
    return {key: np.stack([o[key] for o in observations]) for key in observations[0]}


class Evaluator:
    """Runs `predict` on one full-horizon episode per evaluation goal, all in lockstep, and
    keeps each goal's grip path (what the log's `/evaluation_episodes` and the renderer use)."""

    def __init__(self, spec: EnvSpec, episodes: int, seed: int) -> None:
        self.spec = spec
        self.seeds = evaluation_seeds(seed, episodes)
        self.envs = [make_env(spec) for _ in self.seeds]

    def evaluate(self, predict: Callable[[Observation], np.ndarray], step: int, train_episodes: int) -> EvalResult:
        observations = [env.reset(seed=s)[0] for env, s in zip(self.envs, self.seeds)]
        returns = np.zeros(len(self.envs))
        successes = np.zeros(len(self.envs), dtype=bool)
        reached = np.zeros(len(self.envs), dtype=bool)
        goals = np.array([o["desired_goal"] for o in observations], dtype=np.float64)
        # grips[t, i]: goal i's grip after t steps; the trajectories the log and the renderer replay.
        grips = np.empty((self.spec.horizon + 1, len(self.envs), 3))
        grips[0] = [o["achieved_goal"] for o in observations]
        action_shape = self.envs[0].action_space.shape
        for t in range(1, self.spec.horizon + 1):
            actions = np.asarray(predict(stack_observations(observations)))
            if actions.shape != (len(self.envs), *action_shape):
                raise ReachbenchError(
                    f"predict returned actions of shape {actions.shape}; expected {(len(self.envs), *action_shape)}"
                )
            for i, env in enumerate(self.envs):
                observations[i], reward, _, _, info = env.step(actions[i])
                returns[i] += float(reward)
                successes[i] = bool(info.get("is_success", False))
                reached[i] |= successes[i]
                grips[t, i] = observations[i]["achieved_goal"]
        distances = [float(goal_distance(o["achieved_goal"], o["desired_goal"])) for o in observations]
        trajectories = [
            EvalEpisode(
                goal_index=i,
                ret=float(returns[i]),
                success=bool(successes[i]),
                reached=bool(reached[i]),
                final_distance=distances[i],
                grip=grips[:, i].copy(),
                goal=goals[i],
            )
            for i in range(len(self.envs))
        ]
        return EvalResult(
            step=step,
            episodes=train_episodes,
            success_rate=float(successes.mean()),
            mean_return=float(returns.mean()),
            mean_final_distance=float(np.mean(distances)),
            successes=[bool(s) for s in successes],
            reached_rate=float(reached.mean()),
            reached=[bool(r) for r in reached],
            trajectories=trajectories,
        )

    def state_dict(self) -> list[dict[str, Any]]:
        """The evaluation envs' states: each reset reseeds its goal, but MuJoCo's solver warm
        start carries over from one evaluation to the next."""
        return [capture_env(env) for env in self.envs]

    def load_state_dict(self, state: list[dict[str, Any]]) -> None:
        for env, env_state in zip(self.envs, state, strict=True):
            restore_env(env, env_state)

    def close(self) -> None:
        for env in self.envs:
            env.close()
