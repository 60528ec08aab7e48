"""The package as a user meets it: bundled data paths and the command line."""

import subprocess
import sys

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
