"""``simgesture run``: its progress (redrawn on a terminal, plain lines in a log), its strict
JSON summary, and the files it says it wrote."""

import io
import json
import math
from pathlib import Path

import numpy as np

from simgesture.cli import main
from simgesture.cli.missions import RunProgress
from simgesture.jsonio import dumps, finite, write_json

SHORT = Path(__file__).parent / "study" / "short_quadrotor.toml"

RUNNING = {"goals_completed": 1.0, "commands_accepted": 14.0}


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_is_redrawn_on_a_terminal_and_plain_lines_in_a_log(monkeypatch):
    piped = io.StringIO()
    monkeypatch.setattr("sys.stderr", piped)
    progress = RunProgress(240.0, 2)
    progress(120.0, RUNNING)
    progress(121.0, RUNNING)  # within a few seconds of the last line: held back
    progress.phase("finishing the recording")
    progress.close()
    assert piped.getvalue() == (
        "sim 120/240 s, goals 1/2, 14 commands accepted\n"
        "sim 121/240 s, goals 1/2, 14 commands accepted\n"  # the last one held back
        "finishing the recording ...\n"
    )
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    progress = RunProgress(240.0, 2)
    progress(120.0, RUNNING)
    progress.close()
    assert terminal.getvalue() == "\rsim 120/240 s, goals 1/2, 14 commands accepted\x1b[K\n"


def test_non_finite_numbers_are_null_in_the_json():
    text = json.dumps(finite({"recall": math.nan, "closest": math.inf, "goals": 2}))
    assert json.loads(text) == {"recall": None, "closest": None, "goals": 2}


def strict_json(text: str):
    """``text`` parsed as strict JSON: NaN or Infinity fail."""

    def refuse(constant: str):
        raise AssertionError(f"{constant} in the JSON")

    return json.loads(text, parse_constant=refuse)


def test_json_is_strict_however_deeply_the_nan_sits(tmp_path):
    value = {"a": [math.nan, {"b": -math.inf}], "c": np.float32(1.5), "d": (np.int64(2), 3.0)}
    assert strict_json(dumps(value)) == {"a": [None, {"b": None}], "c": 1.5, "d": [2, 3.0]}
    write_json(tmp_path / "deep" / "x.json", value)
    assert strict_json((tmp_path / "deep" / "x.json").read_text()) == strict_json(dumps(value))


def test_a_reused_out_folder_keeps_no_stale_photos(tmp_path, capsys, monkeypatch):
    import torch

    out = tmp_path / "run"
    argv = ["run", str(SHORT), "--recognizer", "oracle", "--no-camera", "--out", str(out)]
    assert main(argv) == 0  # an earlier run of the same command, and a photo it left
    (out / "photos").mkdir(parents=True)
    (out / "photos" / "photo_00_0012.50s.png").write_bytes(b"an earlier run's")
    capsys.readouterr()
    asked: list[int] = []
    monkeypatch.setattr(torch, "set_num_threads", asked.append)
    assert main(argv) == 0
    captured = capsys.readouterr()
    summary = strict_json(captured.out)
    assert summary["success"] and summary["recognizer"] == "oracle"
    assert strict_json((out / "score.json").read_text())["photos_taken"] == 0
    assert not (out / "photos").exists()
    last = captured.err.strip().splitlines()[-1]
    assert last == f"written to {out}/ (events.jsonl, score.json, recording.rrd)"
    # a mission classifies a window at a time: one torch thread, as a study's workers use,
    # and the caller's count again afterwards
    assert asked == [1, torch.get_num_threads()]
