"""Suite and study files that are not UTF-8 text: one line naming the file, exit code 2."""

import subprocess
import sys

import pytest
import yaml

from reachbench.cli.main import main
from reachbench.core.suite import load_suite

SUITE = {
    "name": "tiny",
    "description": "Café, naïve — UTF-8 text is fine.",
    "algorithms": [{"name": "oracle"}],
    "seeds": [0],
    "budget": {"steps": 20},
    "evaluation": {"every": 0, "episodes": 1},
}
STUDY = {
    "name": "tiny",
    "base": {"algorithm": "oracle", "budget": {"steps": 20}, "evaluation": {"every": 0, "episodes": 1}},
    "search": {"gain": {"type": "float", "low": 1, "high": 20}},
    "objective": "eval_success_auc",
    "seeds": [0],
}
# A Latin-1 file: the 'é' of "Café" is the single byte 0xe9 (UTF-8 has two bytes for it).
LATIN1 = "name: tiny\ndescription: Café\n".encode("latin-1")
PNG = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x10"
CASES = {
    "latin-1": (LATIN1, ":2: not UTF-8 text: byte 0xe9 at column 17 ('é' in Latin-1); save the {what} as UTF-8"),
    "binary": (PNG, ":1: not a text file: byte 0x89 at column 1 is not UTF-8; a {what} must be UTF-8 YAML text"),
    "nul bytes": (
        b"name: ti\x00ny\n",
        ":1: not a text file: control character U+0000 at column 9; a {what} must be UTF-8 YAML text",
    ),
    "utf-16": ("name: tiny\n".encode("utf-16"), ": UTF-16 text; save the {what} as UTF-8"),
}
COMMANDS = {  # command line (FILE for the file) -> what the file is
    "run": (["run", "FILE", "--results", "RESULTS"], "suite file"),
    "status": (["status", "FILE", "--results", "RESULTS"], "suite file"),
    "report": (["report", "FILE", "--results", "RESULTS", "--out", "REPORT"], "suite file"),
    "tune": (["tune", "FILE", "--trials", "1", "--results", "RESULTS"], "study file"),
    "tune-report": (["tune-report", "FILE", "--results", "RESULTS", "--out", "REPORT"], "study file"),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("command", COMMANDS)
def test_a_file_that_is_not_utf8_text_is_one_line_naming_it(tmp_path, capsys, command, case):
    data, message = CASES[case]
    argv, what = COMMANDS[command]
    path = tmp_path / "input.yaml"
    path.write_bytes(data)
    places = {"FILE": str(path), "RESULTS": str(tmp_path / "results"), "REPORT": str(tmp_path / "report")}
    assert main([places.get(arg, arg) for arg in argv]) == 2
    captured = capsys.readouterr()
    assert captured.err == f"reachbench: error: {path}{message.format(what=what)}\n"
    assert captured.out == ""
    assert not (tmp_path / "results").exists() and not (tmp_path / "report").exists()


@pytest.mark.slow
def test_the_command_line_prints_no_traceback(tmp_path):
    path = tmp_path / "suite.yaml"
    path.write_bytes(LATIN1)
    proc = subprocess.run(
        [sys.executable, "-m", "reachbench.cli.main", "run", str(path)], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        f"reachbench: error: {path}:2: not UTF-8 text: byte 0xe9 at column 17 ('é' in Latin-1); save the suite file as UTF-8"
    ]


def test_utf8_text_with_non_ascii_characters_and_a_bom_loads(tmp_path):
    path = tmp_path / "suite.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + yaml.safe_dump(SUITE, allow_unicode=True).encode("utf-8"))
    assert load_suite(path).file.description == SUITE["description"]


def test_a_valid_study_file_still_loads(tmp_path):
    from reachbench.tuning.study_spec import load_study

    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({**STUDY, "description": "Gain — réglage"}, allow_unicode=True), encoding="utf-8")
    assert load_study(path).file.description == "Gain — réglage"
