from pathlib import Path

import numpy as np
import pytest

from simgesture.missions.options import RunOptions
from simgesture.missions.recognizers import (
    BUNDLED_CHECKPOINT,
    RecognizerChoice,
    RecognizerKind,
    make_backend,
)
from simgesture.paths import asset_path
from simgesture.recognition.decisions.online import ConfusionBackend
from simgesture.vocabulary import Gesture


def test_each_kind_parses_and_spells_itself_one_way(tmp_path):
    matrix = tmp_path / "confusion.csv"
    matrix.write_text("")
    checkpoint = asset_path(*BUNDLED_CHECKPOINT)
    for text, kind, spelt in (
        ("model", RecognizerKind.MODEL, "model"),
        (" model ", RecognizerKind.MODEL, "model"),
        (f"model:{checkpoint}", RecognizerKind.MODEL, f"model:{checkpoint.resolve()}"),
        ("oracle", RecognizerKind.ORACLE, "oracle"),
        ("accuracy:0.90", RecognizerKind.ACCURACY, "accuracy:0.9"),
        (f"confusion:{matrix}", RecognizerKind.CONFUSION, f"confusion:{matrix.resolve()}"),
        ("swap:up>down", RecognizerKind.SWAP, "swap:Up>Down@1"),
        ("swap:Up>Down@0.5", RecognizerKind.SWAP, "swap:Up>Down@0.5"),
    ):
        choice = RecognizerChoice.parse(text)
        assert choice.kind is kind and str(choice) == spelt, text
        assert RecognizerChoice.parse(str(choice)) == choice
    assert RecognizerChoice.parse("model").file == checkpoint  # the bundled one
    assert RecognizerChoice.parse("swap:Up>Down@0.5").swap == (Gesture.UP, Gesture.DOWN)


def test_files_may_be_left_unchecked_for_strings_read_back(tmp_path):
    gone = tmp_path / "gone.pt"
    with pytest.raises(FileNotFoundError, match="checkpoint not found"):
        RecognizerChoice.parse(f"model:{gone}")
    choice = RecognizerChoice.parse(f"model:{gone}", require_files=False)
    assert choice.kind is RecognizerKind.MODEL and choice.file == gone.resolve()
    assert str(choice) == f"model:{gone.resolve()}"
    with pytest.raises(ValueError, match="unknown recognizer"):  # still parsed
        RecognizerChoice.parse("orcale", require_files=False)


def test_make_backend_takes_the_parsed_value_only():
    with pytest.raises(TypeError, match="RecognizerChoice"):
        make_backend("oracle", lambda t: None, 1.0, np.random.default_rng(0))
    backend = make_backend(
        RecognizerChoice.parse("accuracy:0.5"), lambda t: None, 1.0, np.random.default_rng(0)
    )
    assert isinstance(backend, ConfusionBackend)


def test_run_options_parse_a_string_once_and_keep_a_parsed_value():
    assert RunOptions(recognizer="accuracy:0.90").recognizer == RecognizerChoice(
        RecognizerKind.ACCURACY, probability=0.9
    )
    choice = RecognizerChoice.parse("oracle")
    assert RunOptions(recognizer=choice).recognizer is choice
    assert RunOptions().recognizer is None
    with pytest.raises(ValueError, match="unknown recognizer"):
        RunOptions(recognizer="bogus")
    with pytest.raises(TypeError):
        RunOptions(recognizer=Path("oracle"))
