import pytest

from simgesture.missions.recognizers import RecognizerChoice, RecognizerKind
from simgesture.study.plan import Condition
from simgesture.study.report.conditions import is_swap, names_rule, nominal_accuracy


def test_a_condition_round_trips_with_and_without_its_rule():
    for text, rule in (
        ("oracle", None),
        ("oracle+evidence", "evidence"),
        ("accuracy:0.9+agreement", "agreement"),
        ("swap:Up>Down@0.5+evidence", "evidence"),
        ("model", None),
    ):
        condition = Condition.parse(text)
        assert condition.rule == rule and str(condition) == text
        assert Condition.parse(str(condition)) == condition
    evidence = Condition.parse("model+evidence")
    assert evidence == Condition(RecognizerChoice(RecognizerKind.MODEL), "evidence")
    with pytest.raises(ValueError, match="unknown recognizer"):  # not a rule: the recogniser
        Condition.parse("oracle+bogus")


def test_conditions_read_back_need_not_find_their_files(tmp_path):
    gone = f"model:{tmp_path / 'gone.pt'}+evidence"
    with pytest.raises(FileNotFoundError):
        Condition.parse(gone)
    assert str(Condition.parse(gone, require_files=False)) == gone
    assert nominal_accuracy(gone) is None and not is_swap(gone) and names_rule(gone)
    assert nominal_accuracy("accuracy:0.8+evidence") == 0.8
    assert is_swap("swap:Up>Down@0.5") and not is_swap("oracle")
    assert nominal_accuracy("not a condition") is None and not is_swap("not a condition")
