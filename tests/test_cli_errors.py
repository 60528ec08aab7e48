"""Bad command-line input is one line naming the flag, with exit status 2 (no traceback, no
run started); the help of run, study, train and ablate explains every option and its default."""

import csv
import re

import numpy as np
import pytest

from simgesture.cli import main
from simgesture.cli.main import build_parser
from simgesture.recognition.decisions.online import ConfusionBackend
from simgesture.vocabulary import GESTURES


def one_error_line(capsys, command: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"simgesture {command}: error: "), err
    return err.strip()


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["run", "quadrotor_waypoints", "--seed", "-1"],
            "--seed must be a finite number at least 0, got -1",
        ),
        (
            ["run", "quadrotor_waypoints", "--camera-fps", "-2"],
            "--camera-fps must be a finite number at least 0, got -2.0",
        ),
        (["run", "quadrotor_waypoints", "--camera-fps", "nan"], "--camera-fps must be"),
        (["run", "quadrotor_waypoints", "--camera-fps", "inf"], "--camera-fps must be"),
        (
            ["run", "quadrotor_waypoints", "--recognizer", "model:"],
            "recognizer 'model:': no checkpoint after 'model:'",
        ),
        (
            ["run", "quadrotor_waypoints", "--recognizer", "confusion:"],
            "recognizer 'confusion:': no file after 'confusion:'",
        ),
        (
            [
                "study",
                "--scenarios",
                "quadrotor_waypoints",
                "--conditions",
                "oracle",
                "--out",
                "x",
                "--seed-offset",
                "-1",
            ],
            "--seed-offset must be a finite number at least 0, got -1",
        ),
        (["train", "no_such_dataset", "--out", "x", "--seed", "-1"], "--seed must be"),
        (["ablate", "no_such_dataset", "--out", "x", "--seed", "-3"], "--seed must be"),
    ],
)
def test_bad_numbers_name_the_flag(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert message in one_error_line(capsys, argv[0])
    assert list(tmp_path.iterdir()) == []  # nothing started, nothing written


def confusion_csv(path, cell=None):
    names = [g.label for g in GESTURES]
    rows = [["true \\ predicted", *names]]
    rows += [
        [name, *(str(int(i == j) * 10) for j in range(len(names)))] for i, name in enumerate(names)
    ]
    if cell is not None:
        rows[3][5] = cell
    with path.open("w", newline="") as handle:
        csv.writer(handle).writerows(rows)
    return path, names[2], names[4]  # the file, the row's and the column's class


@pytest.mark.parametrize(
    "cell, problem",
    [
        ("nan", "'nan' is not a finite, non-negative count"),
        ("inf", "'inf' is not a finite"),
        ("-1", "'-1' is not a finite, non-negative count"),
        ("many", "'many' is not a number"),
    ],
)
def test_a_bad_confusion_cell_names_file_line_and_column(tmp_path, capsys, cell, problem):
    path, _, column = confusion_csv(tmp_path / "confusion.csv", cell)
    with pytest.raises(ValueError) as error:
        ConfusionBackend.from_csv(path, lambda t: None, np.random.default_rng(0))
    assert str(error.value).startswith(f"{path}:4: column {column!r}: {problem}")
    assert (
        main(
            [
                "run",
                "quadrotor_waypoints",
                "--recognizer",
                f"confusion:{path}",
                "--out",
                str(tmp_path / "run"),
            ]
        )
        == 2
    )
    assert f"{path}:4: column {column!r}" in one_error_line(capsys, "run")


def test_a_good_confusion_file_still_loads(tmp_path):
    path, _, _ = confusion_csv(tmp_path / "confusion.csv")
    backend = ConfusionBackend.from_csv(path, lambda t: None, np.random.default_rng(0))
    assert np.allclose(backend.matrix, np.eye(len(GESTURES)))


def option_help(help_text: str) -> dict[str, str]:
    """Each option's invocation (``--seed SEED``) and its help text, from ``--help``."""
    entries: dict[str, str] = {}
    current = None
    for line in help_text.split("options:", 1)[1].splitlines():
        if line.startswith("  -"):
            invocation, _, text = line.strip().partition("  ")
            current = invocation
            entries[current] = text.strip()
        elif current is not None and line.startswith("    "):
            entries[current] = f"{entries[current]} {line.strip()}".strip()
    return entries


REQUIRED = {
    "run": ["quadrotor_waypoints"],
    "study": ["--scenarios", "s", "--conditions", "oracle", "--out", "o"],
    "train": ["data", "--out", "o"],
    "ablate": ["data", "--out", "o"],
}


@pytest.mark.parametrize("command", sorted(REQUIRED))
def test_help_explains_every_option_and_shows_its_default(capsys, command):
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0
    entries = option_help(capsys.readouterr().out)
    assert len(entries) > 5
    for invocation, text in entries.items():
        assert text, f"{command} {invocation}: no help"
    defaults = vars(build_parser().parse_args([command, *REQUIRED[command]]))
    for invocation, text in entries.items():
        flag = re.match(r"--?[\w-]+", invocation)[0]
        value = defaults.get(flag.lstrip("-").replace("-", "_"))
        given = flag in REQUIRED[command]
        if value is not None and value is not False and flag != "-h" and not given:
            assert "default" in text, f"{command} {flag}: default {value!r} not shown"
    if command in ("train", "ablate"):
        assert "(default: lopo)" in entries["--split {loso,lopo}"]
        assert "(default: 0)" in entries["--seed SEED"]
