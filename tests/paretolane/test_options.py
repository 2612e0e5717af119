"""Command-line options checked like parameter-file fields: refused with exit 2, naming option and range."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest
from lc_ros.config_io import Field
from paretolane.config.options import at_least, field_type


def parse(option_type, text: str):
    parser = argparse.ArgumentParser(prog="tool")
    parser.add_argument("--value", type=option_type)
    return parser.parse_args(["--value", text]).value


def test_field_type_converts_and_checks_the_range(capsys):
    lead = field_type(Field(float, 0.0, "s", "lead", 0.0, 3600.0))
    assert parse(lead, "2") == 2.0 and isinstance(parse(lead, "2"), float)
    for text, message in (("-1", "-1.0 out of range; allowed [0, 3600] s"), ("soon", "expected float, got 'soon'")):
        with pytest.raises(SystemExit) as stop:
            parse(lead, text)
        assert stop.value.code == 2 and f"argument --value: {message}" in capsys.readouterr().err


def test_at_least_refuses_smaller_values(capsys):
    assert parse(at_least(int, 1), "3") == 3
    with pytest.raises(SystemExit):
        parse(at_least(int, 1), "0")
    assert "argument --value: 0 out of range; allowed [1, inf]" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        parse(at_least(int, 1), "2.5")  # a count is an integer
    assert "expected int, got '2.5'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["bench", "plan", "--runs", "0"],
        ["bench", "sim", "--steps", "-3"],
        ["study", "convergence", "--step", "0"],
        ["scenario", "--horizon", "-5"],
        ["experiment", "random", "--n", "0"],
    ],
)
def test_commands_refuse_bad_counts_and_durations_without_a_traceback(argv):
    result = subprocess.run([sys.executable, "-m", "paretolane.cli", *argv], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "out of range" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(("argv", "loads_models"), [(["--help"], False), (["topic", "list"], False), (["plan"], True)])
def test_only_the_command_asked_for_is_imported(argv, loads_models):
    """`paretolane --help` and the light commands start in a fraction of a second: the models
    (numba's compiled kernels) load only for a command that uses them."""
    probe = (
        "import sys; from paretolane.cli import build_parser; build_parser(sys.argv[1:]); "
        "print('vehicle_sim.kernels' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == str(loads_models)
