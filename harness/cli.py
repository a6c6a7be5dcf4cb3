"""The `reachbench` command line. Parses flags and hands off; the work lives elsewhere."""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any, Sequence

import yaml

from harness.errors import ReachbenchError


def parse_assignments(text: str, flag: str) -> dict[str, Any]:
    """`a=1,b=[64,64],c=x` -> {'a': 1, 'b': [64, 64], 'c': 'x'}; values parse as YAML scalars/lists."""
    pairs, depth, current = [], 0, ""
    for char in text:
        depth += char in "[{"
        depth -= char in "]}"
        if char == "," and depth == 0:
            pairs.append(current)
            current = ""
        else:
            current += char
    pairs.append(current)
    result: dict[str, Any] = {}
    for pair in filter(None, (p.strip() for p in pairs)):
        key, sep, raw = pair.partition("=")
        if not sep or not key.strip():
            raise ReachbenchError(f"{flag}: expected KEY=VALUE, got {pair!r}")
        try:
            result[key.strip()] = yaml.safe_load(raw) if raw.strip() else ""
        except yaml.YAMLError:
            raise ReachbenchError(f"{flag}: cannot parse the value of {key.strip()!r}: {raw!r}") from None
    return result


def _merge_assignments(values: list[str] | None, flag: str) -> dict[str, Any]:
    merged: dict[str, Any] = {}
    for value in values or []:
        merged.update(parse_assignments(value, flag))
    return merged


def cmd_run(args: argparse.Namespace) -> int:
    from harness.config import resolve_run_config
    from harness.run import execute_run

    if args.algo is None:
        raise ReachbenchError("run: give --algo NAME (see `reachbench algorithms`)")
    if args.steps is None or args.steps <= 0:
        raise ReachbenchError(f"run: --steps must be a positive number of real env steps (got {args.steps})")
    config = resolve_run_config(
        algorithm=args.algo,
        params=_merge_assignments(args.set, "--set"),
        env=_merge_assignments(args.env, "--env"),
        seed=args.seed,
        budget={"steps": args.steps},
        evaluation={"every": args.eval_every, "episodes": args.eval_episodes},
        where="run",
    )
    path = execute_run(config, Path(args.out), progress=not args.quiet)
    from harness.runlog.reader import read_run

    log = read_run(path)
    final = log.evaluations.iloc[-1]
    print(f"{config.label()}: final evaluation success {final.success_rate:.2f} after {final.step} real steps")
    print(f"log: {path}")
    return 0


def cmd_algorithms(args: argparse.Namespace) -> int:
    from harness.registry import load_all

    loaded, problems = load_all()
    for name, cls in sorted(loaded.items()):
        doc = (cls.__doc__ or "").strip().splitlines()[0] if cls.__doc__ else ""
        print(f"{name}: {doc}")
        for field_name, info in cls.Config.model_fields.items():
            annotation = getattr(info.annotation, "__name__", str(info.annotation)).replace("typing.", "")
            note = f"  # {info.description}" if info.description else ""
            print(f"    {field_name}: {annotation} = {info.get_default(call_default_factory=True)!r}{note}")
    for problem in problems:
        print(f"{problem.name}: BROKEN: {problem.reason}")
    return 1 if problems and not loaded else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reachbench",
        description="Benchmark harness for goal-conditioned reaching (FetchReach), replicating "
        "'Model-based RL with DDPG for Arbitrarily Positional Reaching'.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one algorithm on one env spec and seed; writes one MCAP log")
    run.add_argument("--algo", help="algorithm name (see `reachbench algorithms`)")
    run.add_argument("--set", action="append", metavar="KEY=VALUE[,...]", help="algorithm params, e.g. her=true")
    run.add_argument("--env", action="append", metavar="KEY=VALUE[,...]",
                     help="env spec: sim=mujoco, reward=sparse|dense, goal=random|fixed, horizon=N")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--steps", type=int, help="budget in real env steps")
    run.add_argument("--eval-every", type=int, default=500, help="real steps between evaluations (0: start and end only)")
    run.add_argument("--eval-episodes", type=int, default=20, help="evaluation goals")
    run.add_argument("--out", default="results/adhoc", help="directory for the run log (default: results/adhoc)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=cmd_run)

    algos = sub.add_parser("algorithms", help="list registered algorithms with their config fields and defaults")
    algos.set_defaults(handler=cmd_algorithms)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except ReachbenchError as error:
        print(f"reachbench: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("reachbench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
