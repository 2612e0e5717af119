"""Bad files and paths given to the command line: one line naming the file and the problem, exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO_ROOT

LOG = REPO_ROOT / "tests" / "data" / "paper_default_selected.mcap"


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "paretolane.cli", *args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def assert_one_line_exit_2(result: subprocess.CompletedProcess, *expected: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for text in expected:
        assert text in lines[0], lines[0]


@pytest.mark.parametrize(
    ("name", "content", "problem"),
    [
        ("truncated.mcap", LOG.read_bytes()[:1000], "not a readable MCAP file"),  # cut before its first message
        ("random.mcap", bytes(range(256)) * 2, "InvalidMagic"),
        ("empty.mcap", b"", "EndOfFile"),
        ("magic.mcap", b"\x89MCAP0\r\n", "not a readable MCAP file"),
    ],
)
@pytest.mark.parametrize("check", [True, False])
def test_replay_of_a_corrupt_mcap_is_one_line(tmp_path, name, content, problem, check):
    path = tmp_path / name
    path.write_bytes(content)
    args = ["replay", str(path), *(["--check"] if check else ["--rate", "50"])]
    assert_one_line_exit_2(cli(*args, cwd=tmp_path), f"{path}: not a readable MCAP file", problem)


def test_replay_of_a_directory(tmp_path):
    assert_one_line_exit_2(cli("replay", str(tmp_path), cwd=tmp_path), "is a directory, not an MCAP file")


@pytest.mark.parametrize(
    ("content", "problem"),
    [(b"\xff\xfe\x00lane_change: {}", "not UTF-8 text (byte 0)"), (b"", "empty; a parameter file holds a mapping")],
)
@pytest.mark.parametrize("option", ["--scenario", "--drivers", "--planner"])
def test_non_utf8_or_empty_parameter_file(tmp_path, content, problem, option):
    path = tmp_path / "params.yaml"
    path.write_bytes(content)
    assert_one_line_exit_2(cli("plan", option, str(path), cwd=tmp_path), f"{path}: {problem}")


def test_demo_out_not_a_directory_or_not_creatable(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    assert_one_line_exit_2(cli("demo", "--out", str(a_file), cwd=tmp_path), f"--out {a_file}", "Not a directory")
    missing = "/proc/paretolane-cannot-be-here"
    assert_one_line_exit_2(cli("demo", "--out", missing, cwd=tmp_path), f"--out {missing}: cannot create")


def test_record_out_where_nothing_can_be_written_is_one_line(tmp_path):
    """A file in the way of the folder, a folder that cannot be made, a read-only file system
    (/sys, even as root): one line naming --out and why, exit 2, before any node starts."""
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for out, why in ((a_file / "run.mcap", "File exists"), ("/proc/paretolane/run.mcap", "No such file"),
                     ("/sys/paretolane-run.mcap", "")):  # fmt: skip
        done = cli("record", "--out", str(out), cwd=tmp_path)
        assert_one_line_exit_2(done, f"--out {out}: cannot write there", why)


def test_unknown_top_level_key_lists_every_files_keys(tmp_path):
    result = cli("plan", "--set", "nsga2.population=many", cwd=tmp_path)
    assert_one_line_exit_2(result, "unknown key 'nsga2'", "scenario name", "drivers hv, av", "planner followers")


def test_run_of_an_unknown_or_unrunnable_scenario_is_one_line(tmp_path):
    """`paretolane run`: neither a file nor a shipped scenario names the shipped ones; a scenario
    the lockstep cannot run is refused before any node starts."""
    assert_one_line_exit_2(cli("run", "--scenario", "nope", cwd=tmp_path), "--scenario nope", "shipped: ", "default")
    builtin = tmp_path / "two.yaml"
    builtin.write_text("lane_change:\n  more_lane_changers: [30.0]\n")
    assert_one_line_exit_2(cli("run", "--scenario", str(builtin), cwd=tmp_path), "more_lane_changers", "needs backend")
