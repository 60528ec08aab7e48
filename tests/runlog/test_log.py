"""The run log itself: plain JSON values, a file flushed as simulated time goes, read back
whole or as the prefix a cut run left."""

import json
import math

import numpy as np
import pytest

from simgesture.runlog.log import EventLog, FileSink, plain
from simgesture.runlog.reader import RunLogError, digest, read_log
from simgesture.runlog.schema import HOP, LOG_NAME, PARTIAL_NAME


def test_plain_values_are_what_json_reads_back():
    value = {
        "a": np.arange(3, dtype=np.float32) / 4,
        "b": (np.int64(2), np.bool_(True), float("nan"), [1e308, math.inf]),
        "c": None,
    }
    made = plain(value)
    assert made == {"a": [0.0, 0.25, 0.5], "b": [2, True, None, [1e308, None]], "c": None}
    assert json.loads(json.dumps(made, allow_nan=False)) == made
    assert type(plain(np.float64(1.5))) is float  # a float subclass, made a float
    with pytest.raises(TypeError, match="JSON values only"):
        plain({"x": object()})


def test_the_file_is_flushed_each_simulated_second_and_renamed_once_the_run_ended(tmp_path):
    sink = FileSink(tmp_path)
    log = EventLog({"seed": 3}, [sink])
    for step in range(1, 10):  # hops every 0.25 s up to 2.25 s
        log.append(HOP, 0.25 * step, value=step)
    # what is on disk now, before the run ends: the header and the hops up to 2.0 s at least
    on_disk = [json.loads(line) for line in (tmp_path / PARTIAL_NAME).read_text().splitlines()]
    assert on_disk[0]["kind"] == "header" and on_disk[0]["seed"] == 3
    assert on_disk[-1]["t"] >= 2.0
    log.close(complete=True)
    assert not (tmp_path / PARTIAL_NAME).exists()
    back = read_log(tmp_path)
    assert back.complete and list(back.records) == log.records
    assert len(digest(tmp_path / LOG_NAME)) == 64


def test_a_run_that_did_not_end_keeps_its_partial_log(tmp_path):
    log = EventLog({"seed": 1}, [FileSink(tmp_path)])
    log.append(HOP, 0.25, value=1)
    log.close(complete=False)
    back = read_log(tmp_path)
    assert (
        not back.complete
        and not back.ended
        and [r["kind"] for r in back.records]
        == [
            "header",
            "hop",
        ]
    )


def test_a_damaged_line_is_an_error_naming_the_file_and_line(tmp_path):
    (tmp_path / LOG_NAME).write_text('{"kind": "header", "schema": 1}\nnot json\n{"kind": "end"}\n')
    with pytest.raises(RunLogError, match=r"events.jsonl:2: not a JSON record"):
        read_log(tmp_path)
    (tmp_path / LOG_NAME).write_text('{"kind": "hop", "t": 1}\n')
    with pytest.raises(RunLogError, match=r":1: a run log starts with its header"):
        read_log(tmp_path)
