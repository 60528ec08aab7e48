"""Nothing lost, nothing mixed: files written whole or not at all, output folders owned by the
command and settings that wrote them, a study's folder locked while a study writes it."""

import errno
import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import torch

from simgesture.atomic import OutputError, atomic_path, write_text
from simgesture.cli import main
from simgesture.outputs import OWNER_FILE, claim, folder_lock
from simgesture.recognition.model.checkpoint import Recognizer
from tests.recognition.test_model import make_recognizer

SHORT = Path(__file__).parent / "study" / "short_quadrotor.toml"


def test_a_write_that_fails_half_way_keeps_the_earlier_checkpoint(tmp_path, monkeypatch):
    path = make_recognizer().save(tmp_path / "checkpoint.pt")
    before = path.read_bytes()
    real_save = torch.save

    def full_disk(document, target):
        real_save(document, target)
        with open(target, "r+b") as handle:  # half of it on disk, then the disk is full
            handle.truncate(len(before) // 2)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full_disk)
    with pytest.raises(
        OutputError, match=r"the disk is full .* the previous checkpoint.pt is kept"
    ):
        make_recognizer().save(path)
    assert path.read_bytes() == before
    Recognizer.load(path)  # still the good one
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint.pt"]  # no partial file left


def test_an_interrupted_write_leaves_the_file_as_it_was(tmp_path):
    path = write_text(tmp_path / "metrics.json", "{}\n")
    with pytest.raises(KeyboardInterrupt), atomic_path(path) as partial:
        partial.write_text("{half")
        raise KeyboardInterrupt
    assert path.read_text() == "{}\n" and len(list(tmp_path.iterdir())) == 1


def test_a_folder_is_owned_by_the_command_and_settings_that_wrote_it(tmp_path):
    out = tmp_path / "out"
    with claim(out, "train", {"test": "P03"}):
        (out / "metrics.json").write_text("{}")
    record = json.loads((out / OWNER_FILE).read_text())
    assert record == {"command": "train", "settings": {"test": "P03"}, "state": "complete"}
    with pytest.raises(OutputError, match=r"holds the output of `simgesture train`"):
        claim(out, "synth", {})
    with pytest.raises(OutputError, match=r"other settings \(test 'P03' -> 'P04'\)"):
        claim(out, "train", {"test": "P04"})
    assert (out / "metrics.json").exists()  # refused: nothing touched
    with claim(out, "train", {"test": "P03"}):  # the same again: written anew
        assert not (out / "metrics.json").exists()
        (out / "kept.txt").write_text("the new output")
    with claim(out, "train", {"test": "P03"}, resumes=True):  # a command that resumes: kept
        assert (out / "kept.txt").exists()
    with claim(out, "synth", {"seed": 1}, force=True):  # told to replace it: cleared first
        assert not (out / "kept.txt").exists()
        (out / "dataset.toml").write_text("")
    assert sorted(p.name for p in out.iterdir()) == ["dataset.toml", OWNER_FILE]


def test_a_replacement_cut_short_gives_the_earlier_output_back_whole(tmp_path):
    out = tmp_path / "out"
    with claim(out, "train", {"test": "P03"}):
        (out / "metrics.json").write_text("earlier")
        (out / "folds").mkdir()
    with pytest.raises(OSError, match="full"), claim(out, "train", {"test": "P03"}):
        (out / "folds").mkdir()
        (out / "confusion.csv").write_text("half")
        raise OSError("disk full")  # half-way through the new output
    assert sorted(p.name for p in out.iterdir()) == ["folds", "metrics.json", OWNER_FILE]
    assert (out / "metrics.json").read_text() == "earlier"
    assert json.loads((out / OWNER_FILE).read_text())["state"] == "complete"
    with pytest.raises(ValueError), claim(tmp_path / "new", "train", {}):
        raise ValueError("bad data")
    assert not (tmp_path / "new").exists()  # a refused command leaves no folder behind


def test_a_folder_of_files_no_command_recorded_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="holds files simgesture did not record writing"):
        claim(tmp_path, "synth", {})
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_an_interrupted_command_marks_its_output_partial(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt), claim(out, "run", {}):
        (out / "recording.rrd").write_bytes(b"RRF2 the first minutes")
        raise KeyboardInterrupt
    assert json.loads((out / OWNER_FILE).read_text())["state"] == "partial"


HOLDER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from simgesture.outputs import folder_lock
    with folder_lock(sys.argv[1], "`simgesture study`"):
        Path(sys.argv[2]).write_text("held")
        time.sleep(60)
    """
)


def test_a_second_study_into_a_locked_folder_is_refused_and_the_first_keeps_its_rows(
    tmp_path, capsys
):
    out = tmp_path / "study"
    argv = ["study", "--scenarios", str(SHORT), "--conditions", "oracle", "--operators", "1"]
    argv += ["--workers", "1", "--record", "none", "--out", str(out)]
    assert main(argv) == 0
    rows = (out / "results.csv").read_bytes()
    held = tmp_path / "held"
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out), str(held)])
    try:
        while not held.exists():
            time.sleep(0.05)
        capsys.readouterr()
        assert main([*argv[:6], "2", *argv[7:]]) == 2  # another study, more seeds, same --out
        line = capsys.readouterr().err.strip()
        assert line.count("\n") == 0 and "being written by `simgesture study` (pid " in line
        assert (out / "results.csv").read_bytes() == rows
    finally:
        holder.kill()
        holder.wait()
    assert main([*argv[:6], "2", *argv[7:]]) == 0  # the holder gone, the lock went with it


def test_the_lock_is_reentrant_in_one_process(tmp_path):
    with folder_lock(tmp_path), folder_lock(tmp_path):
        pass


@pytest.mark.parametrize(
    "content",
    [b"\x89PNG\x00\xffrandom bytes\n", b"a,b,c\n1,2,3\n"],
    ids=["random bytes", "another header"],
)
def test_a_results_file_a_study_cannot_use_is_refused_untouched(tmp_path, capsys, content):
    out = tmp_path / "study"
    with claim(out, "study", {}):  # a study's folder, whose results file is not one
        (out / "results.csv").write_bytes(content)
    argv = ["study", "--scenarios", str(SHORT), "--conditions", "oracle", "--operators", "1"]
    assert main([*argv, "--workers", "1", "--out", str(out)]) == 2
    line = capsys.readouterr().err.strip()
    assert str(out / "results.csv") in line and "left as it is" in line
    assert (out / "results.csv").read_bytes() == content


def test_commands_refuse_another_command_s_folder_and_force_replaces_it(tmp_path, capsys):
    data = tmp_path / "data"
    synth = ["synth", "--participants", "1", "--sessions", "1", "--out", str(data)]
    assert main(synth) == 0
    run = ["run", str(SHORT), "--recognizer", "oracle", "--no-camera", "--out", str(data)]
    assert main(run) == 2
    assert "holds the output of `simgesture synth`" in capsys.readouterr().err
    assert (data / "P01" / "S1").is_dir()  # nothing touched
    other = ["synth", "--participants", "1", "--sessions", "1", "--seed", "3", "--out", str(data)]
    assert main(other) == 2
    assert "other settings (seed 0 -> 3)" in capsys.readouterr().err
    assert main([*run, "--force"]) == 0  # replaced: the dataset is gone, the run is there
    assert not (data / "P01").exists() and (data / "score.json").is_file()
