"""The reference replication's run logs: where they live, how to lay them out, check and publish them.

The logs live on the orphan branch `reference-logs`, and main's history records that branch
as the second parent of `git merge -s ours` commits whose subject starts `reference-logs: `:
the logs land with main, but no checkout of main holds them (a machine may be
replaced by a new one on which only what landed on main is left). Outside git they travel as
an archive of the finished logs and the manifest (`pack`), for instance as a release asset.

`reports/paper/data/logs.csv` (the report's log manifest) names every log the committed report
was rendered from by its sha256: `verify` checks a directory of logs against it.

Pure functions over paths; git runs as a subprocess. The command line (`reachbench
reference ...`) only parses and prints.
"""

from __future__ import annotations

import csv
import gzip
import io
import os
import re
import shutil
import subprocess
import tarfile
import tempfile
import urllib.request
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from reachbench.core.digest import file_sha256
from reachbench.core.errors import ReachbenchError
from reachbench.core.validation import check_directory_path
from reachbench.runlog.files import is_complete_log

BRANCH = "reference-logs"
MERGE_PREFIX = "reference-logs: "
#: The report's log manifest, relative to the repository's root.
MANIFEST = Path("reports/paper/data/logs.csv")
#: The manifest's name inside an archive and in a directory pulled from one.
ARCHIVE_MANIFEST = "logs.csv"
#: A run still writing, or a probe being published, is never a finished log.
IGNORED = ("*.partial", "*.probe-partial", "*.progress.json", "*.tmp")
#: Not in the .gitignore of a branch made before progress files and snapshots: a running
#: run's progress and its resumable state.
NOT_SAVED = (":!*.progress.json", ":!*.snapshot*")
LOG_SUFFIX = ".mcap"
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_-][A-Za-z0-9_.-]*$")
_DOWNLOAD_TIMEOUT_S = 60


# --------------------------------------------------------------------------- git


def git(repo: Path, *args: str) -> str:
    """Run git in `repo`; a failure is a one-line error with git's own message."""
    result = subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True)
    if result.returncode != 0:
        last = (result.stderr.strip().splitlines() or [f"exit status {result.returncode}"])[-1]
        raise ReachbenchError(f"git {' '.join(args)}: {last}")
    return result.stdout.strip()


def _git_ok(repo: Path, *args: str) -> bool:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True).returncode == 0


def repository_root(start: Path) -> Path:
    """The root of the git work tree holding `start`."""
    if shutil.which("git") is None:
        raise ReachbenchError("git is not installed: the reference logs' history needs it (or pull them with --from ARCHIVE)")
    result = subprocess.run(["git", "-C", str(start), "rev-parse", "--show-toplevel"], capture_output=True, text=True)
    if result.returncode != 0:
        raise ReachbenchError(
            f"{start} is not in a git repository: the reference logs come with the repository's history "
            "(clone it), or pull them with --from ARCHIVE"
        )
    return Path(result.stdout.strip())


def _branch_exists(repo: Path) -> bool:
    return _git_ok(repo, "rev-parse", "--verify", "--quiet", f"refs/heads/{BRANCH}")


def _main_ref(repo: Path) -> str:
    """main where the clone has it, else what is checked out."""
    return "main" if _git_ok(repo, "rev-parse", "--verify", "--quiet", "refs/heads/main") else "HEAD"


def recorded_tip(repo: Path) -> str | None:
    """The logs' newest commit recorded on main: the second parent of main's newest
    `reference-logs: ` merge; None when there is none (or its parent is not in this clone)."""
    merge = git(repo, "log", _main_ref(repo), "--first-parent", "--merges", f"--grep=^{MERGE_PREFIX}", "-1", "--format=%H")
    if not merge or not _git_ok(repo, "cat-file", "-e", f"{merge}^2^{{commit}}"):
        return None
    return git(repo, "rev-parse", f"{merge}^2")


def is_shallow(repo: Path) -> bool:
    return git(repo, "rev-parse", "--is-shallow-repository") == "true"


def _count_logs(worktree: Path) -> int:
    return sum(1 for name in git(worktree, "ls-files", f"*{LOG_SUFFIX}").splitlines() if name)


def _count_added_logs(worktree: Path) -> int:
    """Logs staged in `worktree` that its branch did not hold yet."""
    staged = git(worktree, "diff", "--cached", "--name-only", "--diff-filter=A", "--", f"*{LOG_SUFFIX}")
    return sum(1 for name in staged.splitlines() if name)


def _describe_head(worktree: Path) -> str:
    return git(worktree, "log", "-1", "--format=%h %s")


def new_logs(repo: Path, dest: Path) -> str:
    """Start the logs of a new replication: an empty orphan branch, its worktree at `dest`."""
    if _branch_exists(repo) or recorded_tip(repo) is not None:
        raise ReachbenchError(
            f"the logs already exist (branch {BRANCH} or a '{MERGE_PREFIX}...' merge on main): "
            "pull them with `reachbench reference pull DIR`"
        )
    git(repo, "worktree", "add", "--quiet", "--detach", str(dest))
    git(dest, "checkout", "--quiet", "--orphan", BRANCH)
    git(dest, "rm", "-r", "--quiet", "--cached", ".")
    git(dest, "clean", "-fdxq")
    (dest / ".gitignore").write_text("".join(f"{pattern}\n" for pattern in IGNORED))
    git(dest, "add", ".gitignore")
    git(dest, "commit", "--quiet", "-m", f"{BRANCH}: the reference replication's run logs")
    return f"{dest}: a new, empty {BRANCH}"


def pull_from_history(repo: Path, dest: Path) -> str:
    """The logs' worktree at `dest`, from the branch or else from main's newest recorded merge."""
    if (dest / ".git").exists():
        return f"{dest} already holds the logs' worktree ({_describe_head(dest)})"
    if not _branch_exists(repo):
        tip = recorded_tip(repo)
        if tip is None:
            if is_shallow(repo):
                raise ReachbenchError(
                    f"{repo} is a shallow clone: its history lacks the reference logs; run "
                    "`git fetch --unshallow` (or pull them with --from ARCHIVE)"
                )
            raise ReachbenchError(
                f"no branch {BRANCH} and no '{MERGE_PREFIX}...' merge on main: nothing to pull from the history "
                "(pull an archive with --from ARCHIVE; a new replication starts with `reachbench reference new DIR`)"
            )
        git(repo, "branch", BRANCH, tip)
    git(repo, "worktree", "prune")
    git(repo, "worktree", "add", "--quiet", str(dest), BRANCH)
    return f"{dest}: {_count_logs(dest)} logs ({_describe_head(dest)})"


def save(repo: Path, logs: Path, message: str) -> str:
    """Commit the finished logs of the worktree `logs` on the branch and record the branch on
    main as the second parent of a merge that keeps main's tree (`git merge -s ours`)."""
    if not message.strip():
        raise ReachbenchError("reference save: MESSAGE is empty; say what ran, e.g. 'fig2: 12 runs done'")
    on_branch = (logs / ".git").exists() and _git_ok(logs, "rev-parse", "--git-dir")
    if not on_branch or git(logs, "rev-parse", "--abbrev-ref", "HEAD") != BRANCH:
        raise ReachbenchError(f"{logs} is not a worktree of the branch {BRANCH} (pull it first: reachbench reference pull DIR)")
    if git(repo, "rev-parse", "--abbrev-ref", "HEAD") != "main":
        raise ReachbenchError("reference save: record the logs from a checkout of main")
    git(logs, "add", "-A", "--", ".", *NOT_SAVED)
    # Counted before the commit, so the message can be checked against what it records.
    added = _count_added_logs(logs)
    if not _git_ok(logs, "diff", "--cached", "--quiet"):
        git(logs, "commit", "--quiet", "-m", message)
    tip = git(repo, "rev-parse", BRANCH)
    if recorded_tip(repo) == tip:
        return f"main already records {BRANCH} at {tip[:7]}"
    git(
        repo,
        "merge",
        "--quiet",
        "-s",
        "ours",
        "--allow-unrelated-histories",
        "--no-edit",
        "-m",
        f"{MERGE_PREFIX}{message}",
        BRANCH,
    )
    return f"main records {BRANCH} at {tip[:7]}: {_count_logs(logs)} logs, {added} new"


# --------------------------------------------------------------------------- directories and archives


def _is_log_name(name: str) -> bool:
    return name.endswith(LOG_SUFFIX) and _SAFE_NAME.match(name) is not None


def _place(dest: Path, name: str, source: Iterator[bytes] | Path) -> bool:
    """Put one file at `dest/name`, whole or not at all (a temporary name, then a rename).
    A file already there with the same bytes is kept; one with other bytes is never
    overwritten. Returns whether a file was written."""
    target = dest / name
    fd, tmp = tempfile.mkstemp(dir=dest, prefix=f".{name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as stream:
            if isinstance(source, Path):
                with open(source, "rb") as read:
                    shutil.copyfileobj(read, stream)
            else:
                for block in source:
                    stream.write(block)
        if target.exists():
            if file_sha256(target) != file_sha256(Path(tmp)):
                raise ReachbenchError(f"{target}: already there with other bytes; not overwritten (move it away first)")
            return False
        os.replace(tmp, target)
        return True
    finally:
        Path(tmp).unlink(missing_ok=True)


def _blocks(stream: io.BufferedIOBase) -> Iterator[bytes]:
    while block := stream.read(1 << 20):
        yield block


@dataclass(frozen=True)
class Pulled:
    written: int
    kept: int  # already there with the same bytes
    manifest: bool  # whether the source's manifest came too

    def describe(self, dest: Path, source: str) -> str:
        kept = f", {self.kept} already there" if self.kept else ""
        manifest = f"; its manifest as {dest / ARCHIVE_MANIFEST}" if self.manifest else ""
        return f"{dest}: {self.written} logs from {source}{kept}{manifest}"


def _tally(results: list[tuple[str, bool]]) -> Pulled:
    logs = [written for name, written in results if name != ARCHIVE_MANIFEST]
    return Pulled(sum(logs), len(logs) - sum(logs), any(name == ARCHIVE_MANIFEST for name, _ in results))


def pull_from_directory(source: Path, dest: Path) -> Pulled:
    """Copy the finished logs of `source` (and its manifest, if it has one) into `dest`."""
    if source.resolve() == dest.resolve():
        raise ReachbenchError(f"{source}: the source is DIR itself")
    placed = []
    for path in sorted(source.glob(f"*{LOG_SUFFIX}")):
        if _is_log_name(path.name) and is_complete_log(path):
            placed.append((path.name, _place(dest, path.name, path)))
    if (source / ARCHIVE_MANIFEST).is_file():
        placed.append((ARCHIVE_MANIFEST, _place(dest, ARCHIVE_MANIFEST, source / ARCHIVE_MANIFEST)))
    if not placed:
        raise ReachbenchError(f"{source}: no finished run logs (*{LOG_SUFFIX}) in this directory")
    return _tally(placed)


def _wanted(member_name: str) -> str | None:
    """The name a member takes in DIR: logs and the manifest, wherever the archive keeps them
    (at its top or in a folder); None for anything else. Names are flattened, so no member
    can write outside DIR."""
    name = PurePosixPath(member_name.replace("\\", "/")).name
    return name if _is_log_name(name) or name == ARCHIVE_MANIFEST else None


def pull_from_archive(archive: Path, dest: Path) -> Pulled:
    """Extract the logs (and the manifest) of a .tar, .tar.gz or .zip archive into `dest`."""
    placed = []
    if zipfile.is_zipfile(archive):
        with zipfile.ZipFile(archive) as bundle:
            for info in bundle.infolist():
                name = _wanted(info.filename)
                if name is not None and not info.is_dir():
                    with bundle.open(info) as stream:
                        placed.append((name, _place(dest, name, _blocks(stream))))
    elif _is_tar(archive):
        with tarfile.open(archive) as bundle:
            for member in bundle:
                name = _wanted(member.name)
                stream = bundle.extractfile(member) if member.isfile() else None
                if name is not None and stream is not None:
                    placed.append((name, _place(dest, name, _blocks(stream))))
    else:
        raise ReachbenchError(f"{archive}: not a .tar, .tar.gz or .zip archive")
    if not any(name != ARCHIVE_MANIFEST for name, _ in placed):
        raise ReachbenchError(f"{archive}: the archive holds no run logs (*{LOG_SUFFIX})")
    return _tally(placed)


def _is_tar(path: Path) -> bool:
    try:
        return tarfile.is_tarfile(path)
    except OSError:
        return False


def is_url(source: str) -> bool:
    return source.startswith(("http://", "https://"))


def download(url: str, directory: Path) -> Path:
    """Fetch `url` into a file under `directory` (only ever a URL the user gave)."""
    target = directory / "download"
    try:
        with urllib.request.urlopen(url, timeout=_DOWNLOAD_TIMEOUT_S) as response, open(target, "wb") as stream:
            shutil.copyfileobj(response, stream)
    except (OSError, ValueError) as error:  # URLError and HTTPError are OSErrors
        raise ReachbenchError(f"{url}: cannot download ({error})") from None
    return target


def pull(dest: Path, source: str | None, repo_from: Path) -> str:
    """Lay the reference logs out in `dest` from `source`: None for the repository's history
    (`repo_from` is inside it), else a directory of logs, an archive, or an http(s) URL of one."""
    check_directory_path(dest, "DIR")
    if source is None:
        return pull_from_history(repository_root(repo_from), dest.resolve())
    dest.mkdir(parents=True, exist_ok=True)
    if is_url(source):
        with tempfile.TemporaryDirectory(prefix="reachbench-download-") as scratch:
            return pull_from_archive(download(source, Path(scratch)), dest).describe(dest, source)
    path = Path(source)
    if path.is_dir():
        return pull_from_directory(path, dest).describe(dest, source)
    if path.is_file():
        return pull_from_archive(path, dest).describe(dest, source)
    raise ReachbenchError(
        f"--from {source}: no such directory or archive (give a directory of logs, a .tar, .tar.gz or .zip, or an http(s):// URL)"
    )


# --------------------------------------------------------------------------- the manifest


@dataclass(frozen=True)
class Listed:
    run_id: str
    sha256: str
    size: int | None


def read_manifest(path: Path) -> list[Listed]:
    """The logs a manifest lists as done, with their sha256 (runs listed missing have none)."""
    try:
        with open(path, newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    except FileNotFoundError:
        raise ReachbenchError(f"{path}: no such manifest (run from the repository's root, or give --manifest CSV)") from None
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise ReachbenchError(f"{path}: not a readable CSV manifest ({error})") from None
    needed = {"run_id", "sha256"}
    if not rows or not needed <= set(rows[0]):
        raise ReachbenchError(
            f"{path}: a log manifest needs the columns run_id and sha256 (and bytes), as the report's data/logs.csv has"
        )
    listed = []
    for line, row in enumerate(rows, start=2):
        digest = (row.get("sha256") or "").strip().lower()
        if not digest:
            continue
        if not re.fullmatch(r"[0-9a-f]{64}", digest):
            raise ReachbenchError(f"{path}:{line}: sha256 {digest!r} is not 64 hex digits")
        size = (row.get("bytes") or "").strip()
        listed.append(Listed(row["run_id"].strip(), digest, int(size) if size.isdigit() else None))
    return listed


@dataclass(frozen=True)
class Verification:
    verified: list[str]
    missing: list[str]
    mismatched: list[str]

    @property
    def ok(self) -> bool:
        return not self.missing and not self.mismatched

    @property
    def total(self) -> int:
        return len(self.verified) + len(self.missing) + len(self.mismatched)

    def failures(self) -> str:
        """`missing: a b; mismatched: c`, the logs that do not match the manifest."""
        named = [(word, ids) for word, ids in (("missing", self.missing), ("mismatched", self.mismatched)) if ids]
        return "; ".join(f"{word}: {' '.join(ids)}" for word, ids in named)

    def describe(self, logs: Path, manifest: Path) -> list[str]:
        lines = [
            f"{logs}: {len(self.verified)} of the {self.total} logs that {manifest} lists verified (sha256), "
            f"{len(self.missing)} missing, {len(self.mismatched)} mismatched"
        ]
        if self.missing:
            lines.append(f"  missing: {' '.join(self.missing)}")
        if self.mismatched:
            lines.append(f"  mismatched: {' '.join(self.mismatched)}")
        return lines


def _require_directory(logs: Path) -> None:
    if not logs.is_dir():
        raise ReachbenchError(f"DIR {logs}: not a directory of run logs")


def verify(logs: Path, manifest: Path) -> Verification:
    """Every log the manifest lists against the sha256 of `logs/<run_id>.mcap` (a size that
    differs already tells, without reading the file)."""
    _require_directory(logs)
    verified, missing, mismatched = [], [], []
    for entry in read_manifest(manifest):
        path = logs / f"{entry.run_id}{LOG_SUFFIX}"
        if not path.is_file():
            missing.append(entry.run_id)
        elif (entry.size is not None and path.stat().st_size != entry.size) or file_sha256(path) != entry.sha256:
            mismatched.append(entry.run_id)
        else:
            verified.append(entry.run_id)
    return Verification(verified, missing, mismatched)


# --------------------------------------------------------------------------- publishing


def _tar_info(name: str, size: int) -> tarfile.TarInfo:
    """A member with nothing of this machine in it (owner, times), so that the same logs
    always pack to the same bytes."""
    info = tarfile.TarInfo(name)
    info.size, info.mode, info.mtime = size, 0o644, 0
    info.uid = info.gid = 0
    info.uname = info.gname = ""
    return info


def pack(logs: Path, archive: Path, manifest: Path) -> str:
    """Write `archive` (.tar.gz): every finished log of `logs` and the manifest as logs.csv,
    in a folder `reference-logs/`. Refused unless every log the manifest lists is there with
    its sha256: a published archive must hold what the report was rendered from."""
    if not archive.name.endswith((".tar.gz", ".tgz")):
        raise ReachbenchError(f"{archive}: the archive is a gzipped tar; name it *.tar.gz")
    check = verify(logs, manifest)
    if not check.ok:
        wrong = len(check.missing) + len(check.mismatched)
        raise ReachbenchError(
            f"{logs}: not packed: {wrong} of the {check.total} logs that {manifest} lists do not match it ({check.failures()})"
        )
    names = sorted(p.name for p in logs.glob(f"*{LOG_SUFFIX}") if _is_log_name(p.name) and is_complete_log(p))
    archive.parent.mkdir(parents=True, exist_ok=True)
    partial = archive.with_name(f".{archive.name}.partial")
    try:
        with open(partial, "wb") as raw, gzip.GzipFile(fileobj=raw, mode="wb", mtime=0, filename="") as zipped:
            with tarfile.open(fileobj=zipped, mode="w", format=tarfile.PAX_FORMAT) as bundle:
                manifest_bytes = manifest.read_bytes()
                bundle.addfile(_tar_info(f"{BRANCH}/{ARCHIVE_MANIFEST}", len(manifest_bytes)), io.BytesIO(manifest_bytes))
                for name in names:
                    path = logs / name
                    with open(path, "rb") as stream:
                        bundle.addfile(_tar_info(f"{BRANCH}/{name}", path.stat().st_size), stream)
        os.replace(partial, archive)
    finally:
        partial.unlink(missing_ok=True)
    return (
        f"{archive}: {len(names)} logs ({len(check.verified)} of them listed in {manifest}, all verified) and the "
        f"manifest; sha256 {file_sha256(archive)}"
    )
