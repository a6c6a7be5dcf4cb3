"""`python -m benchmarks [NAME ...]`: run benchmarks and print one table of figures and ratios."""

from __future__ import annotations

import importlib
import sys
import warnings

from reachbench.benchmarks.common import Row, format_table

# Each module has `run() -> list[Row]`; later issues add theirs here.
BENCHMARKS = [
    "algorithms",
    "estimate_accuracy",
    "harness_overhead",
    "suite_parallelism",
    "sim_speed",
    "planning",
    "mppi",
    "ray_vs_local",
]


def main(argv: list[str]) -> int:
    warnings.filterwarnings("ignore")
    names = argv or BENCHMARKS
    unknown = sorted(set(names) - set(BENCHMARKS))
    if unknown:
        print(f"unknown benchmark(s) {', '.join(unknown)}; available: {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    rows: list[Row] = []
    for name in names:
        print(f"running {name} ...", file=sys.stderr, flush=True)
        rows.extend(importlib.import_module(f"benchmarks.{name}").run())
    print(format_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
