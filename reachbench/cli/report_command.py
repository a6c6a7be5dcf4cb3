"""`reachbench report` and `reachbench compare`: what the logs say."""

from __future__ import annotations

import argparse
from pathlib import Path

from reachbench.cli.common import add_results_flag, load_suites
from reachbench.core.errors import ReachbenchError


def cmd_report(args: argparse.Namespace) -> int:
    from reachbench.reports.report import build_report
    from reachbench.reports.verdicts import pilot_evidence
    from reachbench.store.results_dir import ResultStore

    suites = load_suites(args)
    pilot = None
    if args.pilot is not None:
        if args.pilot == args.profile:
            raise ReachbenchError(f"--pilot {args.pilot}: names the profile the report renders; a pilot is another one")
        pilot_suites = load_suites(argparse.Namespace(suites=args.suites, profile=args.pilot))
        pilot = pilot_evidence(pilot_suites, ResultStore(Path(args.pilot_results or args.results)))
    elif args.pilot_results is not None:
        raise ReachbenchError("--pilot-results needs --pilot, the profile the pilot ran")
    index = build_report(
        suites,
        ResultStore(Path(args.results)),
        Path(args.out),
        pictures=not args.no_pictures,
        link_logs=not args.no_log_links,
        readme=Path(args.readme) if args.readme else None,
        pilot=pilot,
        fresh=args.fresh,
    )
    print(f"report: {index.resolve()}")
    print(f"        {index.with_suffix('.md').resolve()}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from reachbench.reports.compare import compare, describe, parse_margins

    margins = parse_margins(args.margin or [])
    comparison = compare(Path(args.a), Path(args.b), load_suites(args), margins)
    print("\n".join(describe(comparison)))
    return 0 if comparison.consistent else 1


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `report` and `compare` subcommands."""
    report = sub.add_parser(
        "report",
        help="render every declared figure, table and claim verdict of the suites from their run logs",
        description="Read the suites' run logs and write index.html and index.md with every declared figure, "
        "its table and the verdict of each claim; missing runs are counted and named, never dropped.",
    )
    report.add_argument("suites", nargs="+", metavar="SUITE.yaml")
    report.add_argument("--profile", help="suite profile the runs were made with")
    add_results_flag(report)
    report.add_argument("--out", default="reports/latest", help="output directory (default: reports/latest)")
    report.add_argument(
        "--no-pictures",
        action="store_true",
        help="leave out the rendered pictures of each curve's final policy (rendering takes seconds per curve)",
    )
    report.add_argument(
        "--no-log-links",
        action="store_true",
        help="name each run's MCAP log by its id instead of linking it (for a report kept without its logs, "
        "such as one committed to a repository; data/logs.csv gives every log's sha256 either way)",
    )
    report.add_argument(
        "--readme",
        metavar="README.md",
        help='also write the claims table ("Does it replicate?") into this file, between the lines '
        "<!-- replication-table:start --> and <!-- replication-table:end -->, its links relative to the file",
    )
    report.add_argument(
        "--fresh",
        action="store_true",
        help="first empty the output's figures/ and data/ (the report's own), so that no figure or CSV file of "
        "an earlier report stays; the report's provenance is taken before, so a committed report keeps a clean commit",
    )
    report.add_argument(
        "--pilot",
        metavar="PROFILE",
        help="set the verdicts of an exploratory pilot beside each claim's: the same suites' claims evaluated the same "
        "way on the runs of this profile (e.g. --profile confirm --pilot paper)",
    )
    report.add_argument(
        "--pilot-results",
        metavar="DIR",
        help="results directory holding the pilot's run logs (default: --results)",
    )
    report.set_defaults(handler=cmd_report)
    compare_parser = sub.add_parser(
        "compare",
        help="compare two results directories over the same suites (a rerun against the reference)",
        description="Compare the run logs of results directory B with those of A (the reference) over the same "
        "suites. A seeded run repeats bit for bit only on the same kind of CPU, so per run family (the same config "
        "but the seed) with logs in both, each per-run metric of the figures' tables and the claims' primary "
        "endpoints is compared over seeds: consistent when the values are equal seed by seed, or when the 90% "
        "Welch t interval of mean(B) - mean(A) lies within +-margin (two one-sided tests at 5%). Each claim's "
        "verdict is evaluated on A and on B (B's logs where it has them, A's elsewhere). Exits 1 on any "
        "inconsistent metric, changed verdict or log that records another config than its name's.",
    )
    compare_parser.add_argument("a", metavar="A", help="the reference results directory")
    compare_parser.add_argument(
        "b", metavar="B", help="the results directory to compare with it (e.g. a rerun of some of its runs)"
    )
    compare_parser.add_argument("suites", nargs="+", metavar="SUITE.yaml")
    compare_parser.add_argument("--profile", help="suite profile the runs were made with")
    compare_parser.add_argument(
        "--margin",
        action="append",
        metavar="METRIC=VALUE",
        help="equivalence margin of a metric, e.g. final_eval_success=0.1: in the metric's units for success-type "
        "metrics (default 0.15), a fraction of |mean of A| for the others, returns and real steps (default 0.2)",
    )
    compare_parser.set_defaults(handler=cmd_compare)
