"""The snapshot file of an unfinished run: format, atomic writes and validation.

A snapshot is `<run_id>.snapshot` beside the run's partial log: a magic line, one line of
JSON header, then a `torch.save` payload (networks, optimisers, buffers, generators, the
log so far). The header says what produced it (run id, config hash, code version) and
carries the payload's length and sha256, so that a truncated or damaged file is refused
before anything of it is unpickled, and so that `status` can read how far the run got
without loading the payload.

A snapshot is written to a temporary name of its writer's own, fsynced and renamed over
the previous one: a write killed halfway never replaces a good snapshot by a bad one.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import socket
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from reachbench.core.provenance import _REPO_ROOT, git_commit, package_versions

SNAPSHOT_SUFFIX = ".snapshot"
TEMP_SUFFIX = ".snapshot.tmp"
MAGIC = b"reachbench-snapshot/1\n"
#: Headers are one short JSON line; a longer first line is not a snapshot header.
_MAX_HEADER = 64 * 1024
#: Packages whose pickled objects (generators, tensors, SB3 buffers) a snapshot holds.
_PICKLED_PACKAGES = ("numpy", "torch", "stable-baselines3", "gymnasium", "gymnasium-robotics", "mujoco")


class SnapshotRefused(Exception):
    """A snapshot that cannot be resumed from; the message is the one-line reason."""


@dataclass(frozen=True)
class Snapshot:
    header: dict[str, Any]
    state: dict[str, Any]


def snapshot_path(results_dir: Path, run_id: str) -> Path:
    return Path(results_dir) / f"{run_id}{SNAPSHOT_SUFFIX}"


def config_hash(canonical_json: str) -> str:
    return hashlib.sha256(canonical_json.encode()).hexdigest()


def code_version() -> str:
    """The git commit, and for a tree with uncommitted changes also a digest of those
    changes: two different dirty trees of one commit are two code versions."""
    commit = git_commit()
    if not commit.endswith("+dirty"):
        return commit
    try:
        diff = subprocess.run(
            ["git", "diff", "HEAD", "--no-ext-diff", "--binary"],
            cwd=_REPO_ROOT,
            capture_output=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return commit
    return f"{commit}:{hashlib.sha256(diff).hexdigest()[:16]}"


def identity(run_id: str, canonical_json: str, algorithm_source: str) -> dict[str, Any]:
    """What a snapshot must match to be resumed from: the run, its config and the code."""
    versions = package_versions()
    return {
        "run_id": run_id,
        "config_sha256": config_hash(canonical_json),
        "code_version": code_version(),
        "algorithm_source": algorithm_source,
        "packages": {name: versions.get(name, "not installed") for name in _PICKLED_PACKAGES},
    }


def write_snapshot(path: Path, header: dict[str, Any], state: dict[str, Any]) -> int:
    """Write `state` with `header` atomically over `path`; returns the file's size in bytes."""
    import torch  # here, not at import: the driver reads headers only, without torch

    buffer = io.BytesIO()
    torch.save(state, buffer)
    payload = buffer.getbuffer()
    full_header = {**header, "payload_bytes": len(payload), "payload_sha256": hashlib.sha256(payload).hexdigest()}
    head = MAGIC + json.dumps(full_header, sort_keys=True).encode() + b"\n"
    tmp = path.with_name(f".{path.name.removesuffix(SNAPSHOT_SUFFIX)}.{os.getpid()}@{socket.gethostname()}{TEMP_SUFFIX}")
    try:
        with open(tmp, "wb") as stream:
            stream.write(head)
            stream.write(payload)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_directory(path.parent)
    return len(head) + len(payload)


def write_snapshot_bytes(path: Path, data: bytes) -> None:
    """Put a snapshot file received whole (from a Ray node) at `path`, atomically."""
    tmp = path.with_name(f".{path.name.removesuffix(SNAPSHOT_SUFFIX)}.{os.getpid()}@{socket.gethostname()}{TEMP_SUFFIX}")
    with open(tmp, "wb") as stream:
        stream.write(data)
        stream.flush()
        os.fsync(stream.fileno())
    os.replace(tmp, path)
    _fsync_directory(path.parent)


def _fsync_directory(directory: Path) -> None:
    # The rename is durable only once the directory entry is; not every OS lets a directory be opened.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_header(path: Path) -> dict[str, Any]:
    """The header of the snapshot at `path`; raises `SnapshotRefused` if it has none."""
    with open(path, "rb") as stream:
        return _header(stream, path)


def _header(stream: io.BufferedIOBase, path: Path) -> dict[str, Any]:
    if stream.read(len(MAGIC)) != MAGIC:
        raise SnapshotRefused(f"{path.name}: not a reachbench snapshot (its first line is not {MAGIC.decode().strip()!r})")
    line = stream.readline(_MAX_HEADER)
    try:
        header = json.loads(line)
    except ValueError:
        raise SnapshotRefused(f"{path.name}: its header line is not JSON (truncated or damaged)") from None
    if not isinstance(header, dict) or not isinstance(header.get("payload_bytes"), int):
        raise SnapshotRefused(f"{path.name}: its header has no payload_bytes (truncated or damaged)")
    return header


def load_snapshot(path: Path, expected: dict[str, Any]) -> Snapshot:
    """The snapshot at `path`, if it is whole and was made by `expected` (see `identity`);
    otherwise `SnapshotRefused` saying which check failed."""
    try:
        with open(path, "rb") as stream:
            header = _header(stream, path)
            payload = stream.read()
    except OSError as error:
        raise SnapshotRefused(f"{path.name}: cannot be read ({error.strerror or error})") from None
    for key, want in expected.items():
        if header.get(key) != want:
            raise SnapshotRefused(f"{path.name}: made with {key} {header.get(key)!r}, this run has {want!r}")
    if len(payload) != header["payload_bytes"]:
        raise SnapshotRefused(f"{path.name}: truncated ({len(payload)} of {header['payload_bytes']} payload bytes)")
    if hashlib.sha256(payload).hexdigest() != header.get("payload_sha256"):
        raise SnapshotRefused(f"{path.name}: damaged (its payload does not match the header's sha256)")
    import torch

    try:
        # The file is this harness's own (its digest just matched): full unpickling is intended.
        state = torch.load(io.BytesIO(payload), map_location="cpu", weights_only=False)
    except Exception as error:  # noqa: BLE001 - any failure to unpickle means: do not resume
        raise SnapshotRefused(f"{path.name}: cannot be unpickled ({type(error).__name__}: {error})") from None
    if not isinstance(state, dict):
        raise SnapshotRefused(f"{path.name}: its payload is a {type(state).__name__}, not a dict")
    return Snapshot(header, state)


def remove_snapshot(results_dir: Path, run_id: str) -> None:
    """The run's snapshot and any temporary file a killed write left."""
    directory = Path(results_dir)
    snapshot_path(directory, run_id).unlink(missing_ok=True)
    for tmp in directory.glob(f".{run_id}.*{TEMP_SUFFIX}"):
        tmp.unlink(missing_ok=True)
