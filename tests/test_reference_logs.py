"""`reachbench reference`: the reference logs survive a machine on which only main is left,
travel as an archive, and are checked against the report's manifest."""

from __future__ import annotations

import csv
import http.server
import os
import shutil
import subprocess
import sys
import tarfile
import threading
import zipfile
from pathlib import Path

import pytest

from reachbench.cli.main import main
from reachbench.core.digest import file_sha256
from reachbench.runlog.files import MCAP_MAGIC

ROOT = Path(__file__).resolve().parents[1]
TOOL = ROOT / "tools" / "reference-logs.sh"
needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout.strip()


def reference(monkeypatch, capsys, cwd: Path, *args: str) -> tuple[int, str, str]:
    monkeypatch.chdir(cwd)
    code = main(["reference", *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def fake_log(path: Path, payload: bytes) -> Path:
    """A file that passes for a finished log: MCAP's magic at both ends."""
    path.write_bytes(MCAP_MAGIC + payload + MCAP_MAGIC)
    return path


def write_manifest(path: Path, logs: dict[str, Path], missing: tuple[str, ...] = ()) -> Path:
    """A manifest in the report's form: the done runs with their sha256 and size, missing ones without."""
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["run_id", "suites", "status", "sha256", "bytes"])
        for run_id, log in logs.items():
            writer.writerow([run_id, "s", "done", file_sha256(log), log.stat().st_size])
        for run_id in missing:
            writer.writerow([run_id, "s", "missing", "", ""])
    return path


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    repo = tmp_path / "repo"
    repo.mkdir()
    git(repo, "init", "--quiet", "--initial-branch=main")
    git(repo, "config", "user.email", "ci@example.invalid")
    git(repo, "config", "user.name", "ci")
    (repo / "code.py").write_text("x = 1\n")
    git(repo, "add", "code.py")
    git(repo, "commit", "--quiet", "-m", "code")
    return repo


@pytest.fixture
def logs(tmp_path: Path) -> dict[str, Path]:
    folder = tmp_path / "finished"
    folder.mkdir()
    return {run_id: fake_log(folder / f"{run_id}.mcap", run_id.encode() * 10) for run_id in ("aaaa", "bbbb", "cccc")}


# --------------------------------------------------------------------------- the history


@needs_git
def test_saved_logs_come_back_on_a_clone_of_main_alone_and_main_keeps_its_tree(repo, tmp_path, monkeypatch, capsys):
    logs = tmp_path / "logs"
    assert reference(monkeypatch, capsys, repo, "new", str(logs))[0] == 0
    (logs / "aaaa.mcap").write_bytes(b"log a")
    (logs / "bbbb.mcap.partial").write_bytes(b"still writing")
    (logs / "bbbb.1@host.progress.json").write_text("{}")
    # A branch made before progress files has no rule for them in its .gitignore.
    (logs / ".gitignore").write_text("*.partial\n*.probe-partial\n*.tmp\n")
    tree_before = git(repo, "rev-parse", "HEAD^{tree}")

    code, out, err = reference(monkeypatch, capsys, repo, "save", str(logs), "fig2: 1 run")
    assert code == 0, err
    assert out.startswith("main records reference-logs at ") and out.endswith(": 1 logs, 1 new\n")
    assert git(repo, "rev-parse", "HEAD^{tree}") == tree_before
    assert git(repo, "log", "-1", "--format=%s") == "reference-logs: fig2: 1 run"

    # A new machine: a clone of main only, no logs branch, no worktree.
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", "--single-branch", "--branch", "main", str(repo), str(clone)], check=True)
    assert "reference-logs" not in git(clone, "branch", "--list")
    restored = tmp_path / "restored"
    code, out, err = reference(monkeypatch, capsys, clone, "pull", str(restored))
    assert code == 0, err
    assert out.startswith(f"{restored}: 1 logs (")
    assert (restored / "aaaa.mcap").read_bytes() == b"log a"
    assert not (restored / "bbbb.mcap.partial").exists() and not (restored / "bbbb.1@host.progress.json").exists()
    assert not (clone / "aaaa.mcap").exists()
    again = reference(monkeypatch, capsys, clone, "pull", str(restored))
    assert again[0] == 0 and "already holds the logs' worktree" in again[1]


@needs_git
def test_a_second_save_records_only_new_logs_and_an_unchanged_one_adds_no_merge(repo, tmp_path, monkeypatch, capsys):
    logs = tmp_path / "logs"
    reference(monkeypatch, capsys, repo, "new", str(logs))
    (logs / "aaaa.mcap").write_bytes(b"a")
    reference(monkeypatch, capsys, repo, "save", str(logs), "batch 1")
    (logs / "cccc.mcap").write_bytes(b"c")
    (logs / "dddd.mcap").write_bytes(b"d")
    code, out, _ = reference(monkeypatch, capsys, repo, "save", str(logs), "batch 2")
    assert code == 0 and out.endswith(": 3 logs, 2 new\n")
    head = git(repo, "rev-parse", "HEAD")
    code, out, _ = reference(monkeypatch, capsys, repo, "save", str(logs), "batch 2 again")
    assert code == 0 and "already records" in out
    assert git(repo, "rev-parse", "HEAD") == head
    assert sorted(git(repo, "ls-tree", "--name-only", "HEAD^2").split()) == [".gitignore", "aaaa.mcap", "cccc.mcap", "dddd.mcap"]


@needs_git
def test_pull_with_nothing_recorded_new_over_existing_logs_and_save_of_a_plain_directory_refuse(
    repo, tmp_path, monkeypatch, capsys
):
    code, _, err = reference(monkeypatch, capsys, repo, "pull", str(tmp_path / "logs"))
    assert code == 2 and "nothing to pull from the history" in err and err.count("\n") == 1
    reference(monkeypatch, capsys, repo, "new", str(tmp_path / "logs"))
    code, _, err = reference(monkeypatch, capsys, repo, "new", str(tmp_path / "other"))
    assert code == 2 and "the logs already exist" in err
    plain = tmp_path / "plain"
    plain.mkdir()
    code, _, err = reference(monkeypatch, capsys, repo, "save", str(plain), "batch 1")
    assert code == 2 and f"{plain} is not a worktree of the branch reference-logs" in err


@needs_git
def test_a_shallow_clone_says_in_one_line_how_to_get_the_history(repo, tmp_path, monkeypatch, capsys):
    logs = tmp_path / "logs"
    reference(monkeypatch, capsys, repo, "new", str(logs))
    (logs / "aaaa.mcap").write_bytes(b"a")
    reference(monkeypatch, capsys, repo, "save", str(logs), "batch 1")
    shallow = tmp_path / "shallow"
    subprocess.run(["git", "clone", "--quiet", "--depth", "1", "--branch", "main", f"file://{repo}", str(shallow)], check=True)
    code, out, err = reference(monkeypatch, capsys, shallow, "pull", str(tmp_path / "restored"))
    assert code == 2 and out == ""
    assert err == (
        f"reachbench: error: {shallow} is a shallow clone: its history lacks the reference logs; run "
        "`git fetch --unshallow` (or pull them with --from ARCHIVE)\n"
    )


@pytest.mark.slow
@needs_git
def test_the_shell_script_is_a_thin_wrapper_of_the_subcommand(repo, tmp_path):
    env = {**os.environ, "REACHBENCH": f"{sys.executable} -m reachbench.cli.main", "PYTHONPATH": str(ROOT)}
    run = lambda *args: subprocess.run(["bash", str(TOOL), *args], cwd=repo, capture_output=True, text=True, env=env)  # noqa: E731
    assert run("new", str(tmp_path / "logs")).returncode == 0
    (tmp_path / "logs" / "aaaa.mcap").write_bytes(b"a")
    saved = run("save", str(tmp_path / "logs"), "batch 1")
    assert saved.returncode == 0 and "1 logs" in saved.stdout, saved.stderr
    git(repo, "worktree", "remove", "--force", str(tmp_path / "logs"))
    git(repo, "branch", "-D", "reference-logs")
    restored = run("restore", str(tmp_path / "again"))
    assert restored.returncode == 0, restored.stderr
    assert (tmp_path / "again" / "aaaa.mcap").read_bytes() == b"a"
    assert run("restore").returncode == 2


# --------------------------------------------------------------------------- verify


def test_verify_counts_verified_missing_and_mismatched_logs_and_names_them(logs, tmp_path, monkeypatch, capsys):
    manifest = write_manifest(tmp_path / "logs.csv", logs, missing=("dddd",))
    folder = logs["aaaa"].parent
    code, out, _ = reference(monkeypatch, capsys, tmp_path, "verify", str(folder), "--manifest", str(manifest))
    assert code == 0
    assert out == f"{folder}: 3 of the 3 logs that {manifest} lists verified (sha256), 0 missing, 0 mismatched\n"

    logs["bbbb"].unlink()
    fake_log(logs["cccc"], b"d" * 40)  # the same size, other bytes
    code, out, _ = reference(monkeypatch, capsys, tmp_path, "verify", str(folder), "--manifest", str(manifest))
    assert code == 1
    assert out.splitlines() == [
        f"{folder}: 1 of the 3 logs that {manifest} lists verified (sha256), 1 missing, 1 mismatched",
        "  missing: bbbb",
        "  mismatched: cccc",
    ]


def test_verify_reads_the_report_manifest_by_default_and_a_missing_one_is_one_line(logs, tmp_path, monkeypatch, capsys):
    folder = logs["aaaa"].parent
    code, _, err = reference(monkeypatch, capsys, tmp_path, "verify", str(folder))
    assert code == 2
    assert err == (
        "reachbench: error: reports/paper/data/logs.csv: no such manifest (run from the repository's root, "
        "or give --manifest CSV)\n"
    )
    (tmp_path / "reports/paper/data").mkdir(parents=True)
    write_manifest(tmp_path / "reports/paper/data/logs.csv", logs)
    assert reference(monkeypatch, capsys, tmp_path, "verify", str(folder))[0] == 0


# --------------------------------------------------------------------------- pack and pull --from


def test_pack_writes_the_same_archive_for_the_same_logs_and_pull_lays_it_out_again(logs, tmp_path, monkeypatch, capsys):
    folder = logs["aaaa"].parent
    (folder / "dddd.mcap.partial").write_bytes(b"unfinished")
    manifest = write_manifest(tmp_path / "logs.csv", logs)
    archive = tmp_path / "out" / "reference-logs.tar.gz"
    code, out, err = reference(monkeypatch, capsys, tmp_path, "pack", str(folder), str(archive), "--manifest", str(manifest))
    assert code == 0, err
    first = file_sha256(archive)
    assert out == f"{archive}: 3 logs (3 of them listed in {manifest}, all verified) and the manifest; sha256 {first}\n"
    with tarfile.open(archive) as bundle:
        assert bundle.getnames() == [
            "reference-logs/logs.csv",
            "reference-logs/aaaa.mcap",
            "reference-logs/bbbb.mcap",
            "reference-logs/cccc.mcap",
        ]
        assert {m.mtime for m in bundle.getmembers()} == {0}
    os.utime(logs["aaaa"], (1, 1))  # another time on the file changes nothing in the archive
    assert reference(monkeypatch, capsys, tmp_path, "pack", str(folder), str(archive), "--manifest", str(manifest))[0] == 0
    assert file_sha256(archive) == first

    pulled = tmp_path / "pulled"
    code, out, _ = reference(monkeypatch, capsys, tmp_path, "pull", str(pulled), "--from", str(archive))
    assert code == 0
    assert out == f"{pulled}: 3 logs from {archive}; its manifest as {pulled / 'logs.csv'}\n"
    assert reference(monkeypatch, capsys, tmp_path, "verify", str(pulled), "--manifest", str(pulled / "logs.csv"))[0] == 0
    code, out, _ = reference(monkeypatch, capsys, tmp_path, "pull", str(pulled), "--from", str(archive))
    assert code == 0 and out.startswith(f"{pulled}: 0 logs from {archive}, 3 already there")


def test_pack_refuses_logs_that_do_not_match_the_manifest(logs, tmp_path, monkeypatch, capsys):
    folder = logs["aaaa"].parent
    manifest = write_manifest(tmp_path / "logs.csv", logs)
    fake_log(logs["bbbb"], b"changed")
    archive = tmp_path / "reference-logs.tar.gz"
    code, _, err = reference(monkeypatch, capsys, tmp_path, "pack", str(folder), str(archive), "--manifest", str(manifest))
    assert code == 2
    assert (
        err
        == f"reachbench: error: {folder}: not packed: 1 of the 3 logs that {manifest} lists do not match it (mismatched: bbbb)\n"
    )
    assert not archive.exists() and not list(tmp_path.glob(".*.partial"))


def test_pull_from_a_directory_and_from_a_zip_and_never_over_other_bytes(logs, tmp_path, monkeypatch, capsys):
    folder = logs["aaaa"].parent
    (folder / "eeee.mcap").write_bytes(b"cut short")  # not a whole MCAP file: not a finished log
    target = tmp_path / "target"
    code, out, _ = reference(monkeypatch, capsys, tmp_path, "pull", str(target), "--from", str(folder))
    assert code == 0 and out == f"{target}: 3 logs from {folder}\n"
    assert sorted(p.name for p in target.iterdir()) == ["aaaa.mcap", "bbbb.mcap", "cccc.mcap"]

    bundle = tmp_path / "logs.zip"
    with zipfile.ZipFile(bundle, "w") as archive:
        archive.writestr("some/folder/ffff.mcap", MCAP_MAGIC + b"f" + MCAP_MAGIC)
        archive.writestr("../../escape.mcap", MCAP_MAGIC + b"x" + MCAP_MAGIC)  # flattened into DIR
        archive.writestr("notes.txt", "not a log")
        archive.writestr("aaaa.mcap", MCAP_MAGIC + b"other bytes" + MCAP_MAGIC)
    code, _, err = reference(monkeypatch, capsys, tmp_path, "pull", str(target), "--from", str(bundle))
    assert code == 2
    assert (
        err
        == f"reachbench: error: {target / 'aaaa.mcap'}: already there with other bytes; not overwritten (move it away first)\n"
    )
    assert logs["aaaa"].read_bytes() == (target / "aaaa.mcap").read_bytes()
    assert not (tmp_path / "escape.mcap").exists() and not (tmp_path.parent / "escape.mcap").exists()
    assert (target / "escape.mcap").exists() and not (target / "notes.txt").exists()
    assert not list(target.glob(".*.tmp"))


def test_pull_downloads_an_archive_from_the_url_it_is_given(logs, tmp_path, monkeypatch, capsys):
    folder = logs["aaaa"].parent
    served = tmp_path / "served"
    served.mkdir()
    with tarfile.open(served / "logs.tar", "w") as bundle:
        for log in logs.values():
            bundle.add(log, arcname=log.name)

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, directory=str(served), **kwargs)

        def log_message(self, *args) -> None:  # the test's stderr is the command's
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        url = f"http://127.0.0.1:{server.server_port}/logs.tar"
        target = tmp_path / "target"
        code, out, _ = reference(monkeypatch, capsys, tmp_path, "pull", str(target), "--from", url)
        assert code == 0 and out == f"{target}: 3 logs from {url}\n"
        assert all((target / log.name).read_bytes() == log.read_bytes() for log in logs.values())
        code, _, err = reference(
            monkeypatch, capsys, tmp_path, "pull", str(target), "--from", url.replace("logs.tar", "gone.tar")
        )
        assert code == 2 and err.startswith(
            f"reachbench: error: {url.replace('logs.tar', 'gone.tar')}: cannot download (HTTP Error 404"
        )
    finally:
        server.shutdown()
        server.server_close()
    assert folder.exists()


def test_pull_from_what_is_neither_a_directory_nor_an_archive(tmp_path, monkeypatch, capsys):
    (tmp_path / "notes.txt").write_text("hello")
    code, _, err = reference(monkeypatch, capsys, tmp_path, "pull", str(tmp_path / "t"), "--from", str(tmp_path / "notes.txt"))
    assert code == 2 and err == f"reachbench: error: {tmp_path / 'notes.txt'}: not a .tar, .tar.gz or .zip archive\n"
    code, _, err = reference(monkeypatch, capsys, tmp_path, "pull", str(tmp_path / "t"), "--from", str(tmp_path / "nothing"))
    assert code == 2 and "no such directory or archive" in err


def test_a_dir_that_is_a_file_or_is_not_there_is_one_line(logs, tmp_path, monkeypatch, capsys):
    taken = tmp_path / "taken"
    taken.write_text("")
    folder = logs["aaaa"].parent
    code, _, err = reference(monkeypatch, capsys, tmp_path, "pull", str(taken), "--from", str(folder))
    assert code == 2 and err == f"reachbench: error: DIR {taken}: exists and is not a directory\n"
    for command in (["verify", str(tmp_path / "nowhere")], ["pack", str(tmp_path / "nowhere"), str(tmp_path / "a.tar.gz")]):
        code, _, err = reference(
            monkeypatch, capsys, tmp_path, *command, "--manifest", str(write_manifest(tmp_path / "m.csv", logs))
        )
        assert code == 2 and err == f"reachbench: error: DIR {tmp_path / 'nowhere'}: not a directory of run logs\n"
