"""tools/reference-logs.sh: the reference logs survive a machine on which only main is left."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "reference-logs.sh"

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True).stdout.strip()


def tool(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(TOOL), *args], cwd=repo, capture_output=True, text=True)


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


def test_saved_logs_come_back_on_a_clone_of_main_alone_and_main_keeps_its_tree(repo: Path, tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    assert tool(repo, "new", str(logs)).returncode == 0
    (logs / "aaaa.mcap").write_bytes(b"log a")
    (logs / "bbbb.mcap.partial").write_bytes(b"still writing")
    (logs / "bbbb.1@host.progress.json").write_text("{}")
    # A branch made before progress files has no rule for them in its .gitignore.
    (logs / ".gitignore").write_text("*.partial\n*.probe-partial\n*.tmp\n")
    tree_before = git(repo, "rev-parse", "HEAD^{tree}")

    saved = tool(repo, "save", str(logs), "sitting 1: 1 run")
    assert saved.returncode == 0, saved.stderr
    assert "1 logs" in saved.stdout
    assert git(repo, "rev-parse", "HEAD^{tree}") == tree_before
    assert git(repo, "log", "-1", "--format=%s") == "reference-logs: sitting 1: 1 run"

    # A new machine: a clone of main only, no logs branch, no worktree.
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "--quiet", "--single-branch", "--branch", "main", str(repo), str(clone)], check=True)
    assert "reference-logs" not in git(clone, "branch", "--list")
    restored = tmp_path / "restored"
    result = tool(clone, "restore", str(restored))
    assert result.returncode == 0, result.stderr
    assert (restored / "aaaa.mcap").read_bytes() == b"log a"
    assert not (restored / "bbbb.mcap.partial").exists() and not (restored / "bbbb.1@host.progress.json").exists()
    assert not (clone / "aaaa.mcap").exists()


def test_a_second_save_records_only_new_logs_and_an_unchanged_one_adds_no_merge(repo: Path, tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    tool(repo, "new", str(logs))
    (logs / "aaaa.mcap").write_bytes(b"a")
    tool(repo, "save", str(logs), "sitting 1")
    (logs / "cccc.mcap").write_bytes(b"c")
    tool(repo, "save", str(logs), "sitting 2")
    head = git(repo, "rev-parse", "HEAD")
    again = tool(repo, "save", str(logs), "sitting 2 again")
    assert again.returncode == 0 and "already records" in again.stdout
    assert git(repo, "rev-parse", "HEAD") == head
    assert sorted(git(repo, "ls-tree", "--name-only", "HEAD^2").split()) == [".gitignore", "aaaa.mcap", "cccc.mcap"]


def test_restore_with_nothing_recorded_and_new_over_existing_logs_refuse(repo: Path, tmp_path: Path) -> None:
    nothing = tool(repo, "restore", str(tmp_path / "logs"))
    assert nothing.returncode == 1 and "nothing to restore" in nothing.stderr
    tool(repo, "new", str(tmp_path / "logs"))
    twice = tool(repo, "new", str(tmp_path / "other"))
    assert twice.returncode == 1 and "already exist" in twice.stderr


def test_save_refuses_a_directory_that_is_not_the_logs_worktree(repo: Path, tmp_path: Path) -> None:
    plain = tmp_path / "plain"
    plain.mkdir()
    result = tool(repo, "save", str(plain), "sitting 1")
    assert result.returncode == 1 and "not a worktree of the branch reference-logs" in result.stderr
