"""The package as a user meets it: bundled data paths and the command line."""

import subprocess
import sys
from pathlib import Path

import pytest

from simgesture.paths import asset_path, data_path, scenario_path


def test_bundled_vehicle_models_resolve():
    assert asset_path("quadrotor", "quadrotor.xml").is_file()
    assert asset_path("rover", "rover.xml").is_file()
    assert scenario_path().is_dir()


def test_unknown_data_kind_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown data kind 'models'"):
        data_path("models")


def test_console_script_is_installed():
    result = subprocess.run(
        [sys.executable, "-m", "simgesture.cli", "--help"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "study" in result.stdout and "bench" in result.stdout


CONSOLE_SCRIPT = Path(sys.executable).parent / "simgesture"


def test_the_installed_console_script_runs_a_real_command(tmp_path):
    """The ``simgesture`` script the install put beside this interpreter: its help, a cheap
    subcommand that does real work, and an unknown subcommand refused."""
    assert CONSOLE_SCRIPT.is_file()
    shown = subprocess.run(
        [str(CONSOLE_SCRIPT), "--help"], capture_output=True, text=True, timeout=60
    )
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.startswith("usage: simgesture")
    assert "synth" in shown.stdout and "study" in shown.stdout and "bench" in shown.stdout

    out = tmp_path / "data"
    synth = subprocess.run(
        [str(CONSOLE_SCRIPT), "synth", "--out", str(out), "--participants", "1", "--sessions", "1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert synth.returncode == 0, synth.stderr
    assert f"dataset written to {out}/ (1 participants x 1 sessions)" in synth.stdout
    assert (out / "dataset.toml").is_file()
    assert sorted(p.name for p in (out / "P01" / "S1").iterdir()) == [
        "glove_left.csv",
        "glove_right.csv",
        "labels.csv",
        "watch_left.csv",
        "watch_right.csv",
    ]

    refused = subprocess.run(
        [str(CONSOLE_SCRIPT), "fly-to-the-moon"], capture_output=True, text=True, timeout=60
    )
    assert refused.returncode == 2
    assert "invalid choice: 'fly-to-the-moon'" in refused.stderr and refused.stdout == ""
