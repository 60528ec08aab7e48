"""How ``simgesture train`` and ``ablate`` read a dataset: ``--max-gap`` and ``--rate-tolerance``
override the manifest for one run, ``--skip-bad-sessions`` leaves out what the reader rejects.

The experiment itself is replaced by a stub that stops with the dataset it was given: what is
under test is the reading, not the training.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from simgesture.cli import main

from .streams.test_timing_limits import REFUSED, TOLERANT, write_timing_dataset


class Handed(Exception):
    """Raised by the stubbed experiment with the dataset the command read."""

    def __init__(self, dataset) -> None:
        super().__init__("stub")
        self.dataset = dataset


def _stop(dataset, *args, **kwargs):
    raise Handed(dataset)


@pytest.fixture(autouse=True)
def stub_experiments(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("simgesture.recognition.training.experiment.run_experiment", _stop)
    monkeypatch.setattr("simgesture.recognition.training.ablation.run_ablation", _stop)


def read_by(command: str, root: Path, *flags: str) -> list[str]:
    """The session keys ``command`` hands to its experiment."""
    with pytest.raises(Handed) as handed:
        main([command, str(root), "--out", str(root.parent / "out"), *flags])
    return [s.key for s in handed.value.dataset.sessions]


@pytest.mark.parametrize("command", ["train", "ablate"])
def test_defaults_refuse_a_bad_session_by_name(
    tmp_path: Path, command: str, capsys: pytest.CaptureFixture
) -> None:
    root = write_timing_dataset(tmp_path / "ds")
    assert main([command, str(root), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"simgesture {command}: error: {REFUSED['P02']}"
    )


@pytest.mark.parametrize("command", ["train", "ablate"])
def test_flags_accept_what_the_defaults_refuse(
    tmp_path: Path, command: str, capsys: pytest.CaptureFixture
) -> None:
    root = write_timing_dataset(tmp_path / "ds")
    flags = ("--max-gap", "1", "--rate-tolerance", "0.5")
    assert read_by(command, root, *flags) == ["P01/S1", "P02/S1", "P03/S1", "P04/S1"]
    assert (
        "repaired: P04/S1/watch.csv: filled 1 gap (longest 0.350 s) by interpolation"
        in capsys.readouterr().err.splitlines()
    )


@pytest.mark.parametrize(
    ("flags", "refused"),
    [
        (("--max-gap", "0.3"), "P04"),
        (("--rate-tolerance", "0.2"), "P02"),
    ],
)
def test_flags_override_the_manifest_and_its_devices(
    tmp_path: Path, capsys: pytest.CaptureFixture, flags: tuple[str, ...], refused: str
) -> None:
    root = write_timing_dataset(tmp_path / "ds", top=TOLERANT, device=TOLERANT)
    assert read_by("train", root) == ["P01/S1", "P02/S1", "P03/S1", "P04/S1"]
    assert main(["train", str(root), "--out", str(tmp_path / "out"), *flags]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert err.startswith(f"simgesture train: error: {refused}/S1/watch.csv")


@pytest.mark.parametrize("command", ["train", "ablate"])
def test_skip_bad_sessions_reports_each_reason_and_a_count(
    tmp_path: Path, command: str, capsys: pytest.CaptureFixture
) -> None:
    root = write_timing_dataset(tmp_path / "ds", top="rate_tolerance = 0.5\n")
    assert read_by(command, root, "--skip-bad-sessions") == ["P01/S1", "P02/S1", "P03/S1"]
    assert capsys.readouterr().err.splitlines()[-2:] == [
        f"skipped: {REFUSED['P04']}",
        "skipped 1 of 4 sessions (--skip-bad-sessions)",
    ]
    assert read_by(command, root, "--skip-bad-sessions", "--rate-tolerance", "0.1") == ["P01/S1"]
    assert capsys.readouterr().err.splitlines()[-4:] == [
        *(
            f"skipped: {REFUSED[p]}".replace("20%", "10%").replace("0.2)", "0.1)")
            for p in ("P02", "P03", "P04")
        ),
        "skipped 3 of 4 sessions (--skip-bad-sessions)",
    ]


def test_skipping_every_session_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    root = write_timing_dataset(tmp_path / "ds", participants=("P03", "P04"))
    assert main(["train", str(root), "--out", str(tmp_path / "out"), "--skip-bad-sessions"]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"simgesture train: error: {root}: every session (2) was rejected and skipped; the "
        f"first: {REFUSED['P03']}"
    )


@pytest.mark.parametrize(
    ("flag", "value", "problem"),
    [
        ("--max-gap", "0", "the value must be a positive number of seconds, got 0.0"),
        ("--max-gap", "soon", "'soon' is not a number"),
        (
            "--rate-tolerance",
            "20",
            "the value must be a fraction between 0 and 1 (0.2 is 20 %), got 20.0",
        ),
    ],
)
def test_bad_flag_values_are_usage_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture, flag: str, value: str, problem: str
) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["ablate", str(tmp_path), "--out", str(tmp_path / "out"), flag, value])
    assert exit_.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()  # a usage error is one line
    assert (
        line
        == f"simgesture ablate: error: argument {flag}: {problem} (see simgesture ablate --help)"
    )
