"""`reachbench reference`: the reference replication's logs (pull, verify, save, pack, new)."""

from __future__ import annotations

import argparse
from pathlib import Path

from reachbench.cli.common import MANIFEST_PATH


def cmd_reference_new(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import new_logs, repository_root

    print(new_logs(repository_root(Path.cwd()), Path(args.logs).resolve()))
    return 0


def cmd_reference_pull(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import pull

    print(pull(Path(args.logs), args.source, Path.cwd()))
    return 0


def cmd_reference_verify(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import verify

    logs, manifest = Path(args.logs), Path(args.manifest)
    check = verify(logs, manifest)
    print("\n".join(check.describe(logs, manifest)))
    return 0 if check.ok else 1


def cmd_reference_save(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import repository_root, save

    print(save(repository_root(Path.cwd()), Path(args.logs).resolve(), args.message))
    return 0


def cmd_reference_pack(args: argparse.Namespace) -> int:
    from reachbench.store.reference_logs import pack

    print(pack(Path(args.logs), Path(args.archive), Path(args.manifest)))
    return 0


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """The `reference` subcommand and its own subcommands."""
    reference = sub.add_parser(
        "reference",
        help="the reference replication's logs: pull, verify, save, pack",
        description="The reference replication's run logs live on the branch reference-logs, recorded in main's "
        "history (never in its tree), and can travel as an archive (docs/reference.md). `pull` lays them out in "
        "a directory, `verify` checks them against the report's manifest, `save` commits new logs and records "
        "them on main, `pack` writes the archive to publish, `new` starts the logs of a new replication.",
    )
    reference_sub = reference.add_subparsers(dest="reference_command", required=True)
    pull = reference_sub.add_parser(
        "pull",
        help="lay the reference logs out in DIR",
        description="Lay the reference logs out in DIR. By default from the repository's history: the branch "
        "reference-logs, or else main's newest 'reference-logs: ' merge, as a git worktree at DIR (a shallow "
        "clone lacks that history: `git fetch --unshallow` it). With --from: a directory of .mcap logs, a .tar, "
        ".tar.gz or .zip archive of them (as `pack` writes), or an http(s):// URL of such an archive, downloaded. "
        "A log already in DIR with other bytes is never overwritten.",
    )
    pull.add_argument("logs", metavar="DIR")
    pull.add_argument("--from", dest="source", metavar="SOURCE", help="a directory of logs, an archive, or an http(s) URL of one")
    pull.set_defaults(handler=cmd_reference_pull)
    verify = reference_sub.add_parser(
        "verify",
        help="check DIR's logs against the sha256 the report's manifest lists",
        description="Check every log that the manifest lists as done against the sha256 of DIR/<run_id>.mcap and "
        "print how many are verified, missing and mismatched (naming them). Exits 1 on any missing or mismatched log.",
    )
    verify.add_argument("logs", metavar="DIR")
    verify.add_argument(
        "--manifest",
        metavar="CSV",
        default=str(MANIFEST_PATH),
        help=f"the log manifest, a report's data/logs.csv (default: {MANIFEST_PATH})",
    )
    verify.set_defaults(handler=cmd_reference_verify)
    save_parser = reference_sub.add_parser(
        "save",
        help="commit DIR's finished logs on the branch and record it on main",
        description="Commit the finished logs of DIR, the worktree of the branch reference-logs (partial logs, "
        "progress files and snapshots are left out), then record the branch on main as the second parent of a "
        "merge that keeps main's tree (git merge -s ours). Run it from a checkout of main.",
    )
    save_parser.add_argument("logs", metavar="DIR")
    save_parser.add_argument("message", metavar="MESSAGE", help="what ran, e.g. 'fig2: 12 runs done'")
    save_parser.set_defaults(handler=cmd_reference_save)
    pack_parser = reference_sub.add_parser(
        "pack",
        help="write a .tar.gz of DIR's finished logs and the manifest, to publish",
        description="Write ARCHIVE (.tar.gz): every finished log of DIR and the manifest as logs.csv, under a folder "
        "reference-logs/, the same bytes for the same logs. Refused unless every log the manifest lists is in DIR "
        "with its sha256. `pull --from ARCHIVE` (or its URL) lays it out again.",
    )
    pack_parser.add_argument("logs", metavar="DIR")
    pack_parser.add_argument("archive", metavar="ARCHIVE")
    pack_parser.add_argument(
        "--manifest",
        metavar="CSV",
        default=str(MANIFEST_PATH),
        help=f"the log manifest to check against and include (default: {MANIFEST_PATH})",
    )
    pack_parser.set_defaults(handler=cmd_reference_pack)
    new_parser = reference_sub.add_parser(
        "new",
        help="start the logs of a new replication: an empty branch, its worktree at DIR",
        description="Start the logs of a new replication: an empty orphan branch reference-logs with a .gitignore "
        "that keeps unfinished logs out, and its worktree at DIR. Refused where the logs exist already.",
    )
    new_parser.add_argument("logs", metavar="DIR")
    new_parser.set_defaults(handler=cmd_reference_new)
