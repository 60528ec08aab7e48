"""``simgesture run``'s progress line and its summary: a line only on a terminal."""

import io
import json
import math

from simgesture.cli import RunProgress
from simgesture.missions.episode import jsonable

RUNNING = {"goals_completed": 1.0, "commands_accepted": 14.0}


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_line_is_drawn_only_on_a_terminal(monkeypatch):
    piped = io.StringIO()
    monkeypatch.setattr("sys.stderr", piped)
    progress = RunProgress(240.0, 2)
    progress(120.0, RUNNING)
    progress.close()
    assert piped.getvalue() == ""
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    progress = RunProgress(240.0, 2)
    progress(120.0, RUNNING)
    progress.close()
    assert terminal.getvalue() == "\rsim 120/240 s, goals 1/2, 14 commands accepted\n"


def test_non_finite_numbers_are_null_in_the_json():
    text = json.dumps(jsonable({"recall": math.nan, "closest": math.inf, "goals": 2}))
    assert json.loads(text) == {"recall": None, "closest": None, "goals": 2}
