"""One style and one error convention for every command: every option says what it does, a
usage error is one line and exit 2, a failed mission exits 3, and renamed options still work
for a release with a warning."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from simgesture.cli import main
from simgesture.cli.common import EXIT_BAD_INPUT, EXIT_MISSION_FAILED
from simgesture.cli.main import build_parser

SHORT = Path(__file__).parent / "study" / "short_quadrotor.toml"


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    found = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found[name] = sub
                found |= {f"{name} {k}": v for k, v in subcommands(sub).items()}
    return found


def commands() -> dict[str, argparse.ArgumentParser]:
    """Every command, and every subcommand (``bench mission``) beside it."""
    return subcommands(build_parser())


def test_every_option_of_every_command_says_what_it_does() -> None:
    found = commands()
    assert {"run", "study", "train", "explain", "operating-points", "export", "view"} <= set(found)
    assert {"bench mission", "bench recognizer", "bench study"} <= set(found)
    silent = [
        f"{name} {action.option_strings or action.dest}"
        for name, parser in found.items()
        for action in parser._actions
        if not isinstance(action, argparse._HelpAction) and not action.help
    ]
    assert silent == []


@pytest.mark.parametrize(
    "argv",
    [
        ["study", "--conditions", "oracle", "--out", "x"],  # no --scenarios
        ["explain", "only-a-checkpoint"],
        ["run", "quadrotor_waypoints", "--no-such-option"],
    ],
)
def test_a_usage_error_is_one_line_naming_the_command(argv, capsys) -> None:
    with pytest.raises(SystemExit) as stopped:
        main(argv)
    assert stopped.value.code == EXIT_BAD_INPUT
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(f"simgesture {argv[0]}: error: ") and line.endswith("--help)")


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    code = main(["export", str(tmp_path / "none.pt"), "--out", str(tmp_path / "m.onnx")])
    assert code == EXIT_BAD_INPUT
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith("simgesture export: error: ") and "none.pt" in line


def test_an_unexpected_error_shows_its_traceback(monkeypatch) -> None:
    def broken(*_: object) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr("simgesture.recognition.deploy.model_card.describe", broken)
    with pytest.raises(ZeroDivisionError):
        main(["info", "anything.pt"])


def test_a_failed_mission_exits_3_and_can_skip_its_recording(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["run", str(SHORT), "--recognizer", "accuracy:0", "--no-record", "--out", str(out)]
    assert main(argv) == EXIT_MISSION_FAILED
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("mission failed: ")
    assert err[-2].startswith(f"written to {out}/ (events.jsonl, score.json")
    assert "recording" not in err[-2]
    assert not json.loads((out / "score.json").read_text())["success"]
    assert not (out / "recording.rrd").exists()


STUDY = ["study", "--scenarios", "s.toml", "--conditions", "oracle", "--out", "o"]
TRAIN = ["train", "data", "--out", "o"]


@pytest.mark.parametrize(
    ("argv", "old", "field", "value"),
    [
        ([*STUDY, "--seeds", "3"], "--seeds", "operators", 3),
        ([*STUDY, "--workers", "0"], "--workers 0", "workers", None),
        ([*TRAIN, "--threshold", "0.8"], "--threshold", "label_coverage", 0.8),
        (
            ["operating-points", "c.pt", "d", "--out", "o", "--select", "P01/S1, P02"],
            "--select",
            "sessions",
            ["P01/S1", "P02"],
        ),
    ],
)
def test_a_renamed_option_still_works_with_a_warning(argv, old, field, value, capsys) -> None:
    args = build_parser().parse_args(argv)
    assert getattr(args, field) == value
    assert f"warning: {old} is deprecated" in capsys.readouterr().err


def test_the_new_spellings_parse_silently(capsys) -> None:
    args = build_parser().parse_args([*STUDY, "--operators", "3", "--workers", "2"])
    train = build_parser().parse_args([*TRAIN, "--label-coverage", "0.8"])
    assert (args.operators, args.workers, train.label_coverage) == (3, 2, 0.8)
    assert build_parser().parse_args(STUDY).workers is None  # every core
    assert capsys.readouterr().err == ""


def test_run_and_study_record_camera_frames_at_the_same_rate() -> None:
    run = build_parser().parse_args(["run", "quadrotor_waypoints"])
    study = build_parser().parse_args(STUDY)
    assert run.camera_fps == study.camera_fps > 0


def test_a_bad_value_for_an_old_spelling_is_a_usage_error(capsys) -> None:
    with pytest.raises(SystemExit) as stopped:
        main([*STUDY, "--seeds", "abc"])
    assert stopped.value.code == EXIT_BAD_INPUT
    assert "argument --seeds: invalid int value: 'abc'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        [*TRAIN, "--participants", "P01, P02,"],
        [*TRAIN, "--test", "P01,P02"],
        [*TRAIN, "--folds", "P01,P02"],
        ["ablate", "data", "--out", "o", "--participants", "P01,P02"],
        ["curve", "data", "--out", "o", "--participants", "P01,P02"],
        ["sensors", "c.pt", "d", "--participants", "P01,P02"],
        ["enrol", "c.pt", "d", "--out", "o", "--participants", "P01,P02"],
        ["explain", "c.pt", "d", "--sessions", "P01,P02"],
        ["operating-points", "c.pt", "d", "--out", "o", "--sessions", "P01,P02"],
        ["results-table", "r", "--folds", "P01,P02"],
    ],
)
def test_every_option_that_selects_data_takes_names_one_way(argv, capsys) -> None:
    flag = argv[-2]
    args = build_parser().parse_args(argv)
    assert getattr(args, flag.lstrip("-")) == ["P01", "P02"]
    with pytest.raises(SystemExit) as stopped:
        main([*argv[:-1], " , "])
    assert stopped.value.code == EXIT_BAD_INPUT
    assert f"argument {flag}: no names in" in capsys.readouterr().err
