"""The misclassification-impact study: planning, backends, resuming, sanity, report."""

import csv
import dataclasses
import itertools
import math
import subprocess
from pathlib import Path

import pytest

from simgesture.cli import main
from simgesture.missions import recognizers
from simgesture.study import executors, worker
from simgesture.study.plan import RunKey, StudySpec, parse_conditions, scenario_files
from simgesture.study.report.conditions import nominal_accuracy
from simgesture.study.report.rates import success_rate, wilson_interval
from simgesture.study.results import ResultsTable
from simgesture.study.runner import COLUMNS, run_study
from simgesture.study.worker import run_directory
from simgesture.viz.view import find_rerun_executable

HERE = Path(__file__).parent
SHORT = [HERE / "short_quadrotor.toml", HERE / "short_rover.toml"]
RERUN = str(find_rerun_executable())
TINY = ("oracle", "accuracy:0.7", "swap:Straight>Stop@1")


def tiny_spec(conditions=TINY, seeds=(0, 1), record="none"):
    return StudySpec(scenario_files(SHORT), parse_conditions(",".join(conditions)), seeds, record)


def comparable(table):
    """Every cell but the wall-clock time, which no two runs share, and the digest of the log,
    which holds it (NaN reads back as None, so rows compare equal)."""
    return {
        key: {c: v for c, v in row.items() if c not in ("wall_time_s", "log_digest")}
        for key, row in table.rows.items()
    }


def test_local_and_ray_backends_give_identical_results(tmp_path):
    spec = tiny_spec()
    local = run_study(spec, tmp_path / "local", workers=2, backend="local", progress=False)
    on_ray = run_study(spec, tmp_path / "ray", workers=2, backend="ray", progress=False)
    assert len(local.rows) == 12 and not any(r["error"] for r in local.rows.values())
    assert comparable(local) == comparable(on_ray)
    with (tmp_path / "local" / "results.csv").open() as handle:
        keys = [(r["scenario"], r["condition"], int(r["seed"])) for r in csv.DictReader(handle)]
    assert keys == sorted(keys)  # written in run order, whatever order runs finished in


def test_a_resumed_study_runs_only_what_is_missing(tmp_path, monkeypatch):
    executed = []
    real = executors.execute

    def counting(task):
        executed.append(task.key)
        return real(task)

    monkeypatch.setattr(executors, "execute", counting)
    run_study(tiny_spec(("oracle",), seeds=(0,)), tmp_path, progress=False)
    assert len(executed) == 2
    results = tmp_path / "results.csv"
    with results.open("a") as handle:
        handle.write("short-rover,oracle,1,Tr")  # a row cut short by an interruption
    reopened = ResultsTable(results, COLUMNS)  # a next row must not be glued onto it
    reopened.append({"scenario": "x", "condition": "oracle", "seed": 5, "success": True})
    assert RunKey("x", "oracle", 5) in ResultsTable(results, COLUMNS)
    lines = results.read_text().splitlines()
    results.write_text("\n".join(lines[:-1]) + "\n")  # take that row out again
    executed.clear()
    table = run_study(tiny_spec(("oracle",), seeds=(0, 1)), tmp_path, progress=False)
    assert sorted(executed) == sorted(k for k in table.rows if k.seed == 1)
    assert len(table.rows) == 4
    with results.open() as handle:
        assert len(list(csv.DictReader(handle))) == 4
    executed.clear()
    run_study(tiny_spec(("oracle",), seeds=(0, 1)), tmp_path, progress=False)
    assert executed == []


def test_success_falls_with_recognition_accuracy(tmp_path):
    levels = ("oracle", "accuracy:0.9", "accuracy:0.7", "accuracy:0.4")
    seeds = (0, 1, 2)
    table = run_study(tiny_spec(levels, seeds=seeds), tmp_path, workers=2, progress=False)
    rows = list(table.rows.values())
    assert len(rows) == len(levels) * len(SHORT) * len(seeds)
    assert not any(r["error"] for r in rows)  # a broken run is no failed mission
    # Seeded, so reproducible: how many of the runs at each level succeed.
    successes = [sum(r["success"] is True for r in rows if r["condition"] == c) for c in levels]
    assert successes[0] == len(SHORT) * len(seeds), successes  # the oracle never fails
    for better, worse in itertools.pairwise(successes):
        assert worse <= better, successes  # never more successes at a lower accuracy
    assert successes[-1] < successes[0], successes  # and fewer at the lowest than the highest
    assert success_rate(r for r in rows if r["condition"] == "oracle").value == 1.0
    report = (tmp_path / "report.md").read_text()
    assert "accuracy:0.4" in report and (tmp_path / "accuracy.png").stat().st_size > 1000
    gestures = report.split("### The operator's gestures in the loop")[1]
    oracle_line = next(line for line in gestures.splitlines() if line.startswith("| oracle"))
    assert oracle_line.split(" | ")[2].split()[0] == "1.000"  # the oracle's recall (± SE)


def test_a_worker_loads_the_model_once_for_all_its_runs(tmp_path, monkeypatch):
    from simgesture.recognition.deploy import inference

    loads = []
    real = inference.load_for_inference

    def counting(path, engine):  # a checkpoint, or its cached graph: what a run classifies with
        loads.append(path)
        return real(path, engine)

    monkeypatch.setattr(inference, "load_for_inference", counting)
    recognizers.load_recognizer.cache_clear()
    spec = StudySpec(
        scenario_files(SHORT), parse_conditions("model"), (0, 1), "none", time_limit_s=4.0
    )
    table = run_study(spec, tmp_path, workers=1, progress=False)
    assert len(table.rows) == 4 and not any(r["error"] for r in table.rows.values())
    assert len(loads) == 1


def test_failed_runs_keep_their_recordings_and_the_report_links_them(tmp_path):
    spec = tiny_spec(
        ("oracle", "swap:Engine Start Left>Cut Engine Left@1"), seeds=(0,), record="failures"
    )
    table = run_study(spec, tmp_path, progress=False)
    rows = list(table.rows.values())
    failed = [r for r in rows if not r["success"]]
    assert failed and all(r["condition"].startswith("swap:") for r in failed)
    for row in failed:
        assert (tmp_path / row["recording"]).stat().st_size > 0
    assert all(r["recording"] is None for r in rows if r["success"])
    report = (tmp_path / "report.md").read_text()
    assert "Criticality" in report and failed[0]["recording"] in report
    assert not any(p.is_dir() and not any(p.iterdir()) for p in (tmp_path / "runs").rglob("*"))
    # every run keeps its log, the successes too
    assert all((tmp_path / "runs").rglob("events.jsonl"))
    assert len(list((tmp_path / "runs").rglob("events.jsonl"))) == len(rows)


def test_keeping_failures_exports_their_recordings_from_the_logs_as_flown(tmp_path):
    """A failure is not flown twice: its recording is made from its log afterwards, the
    sensor samples synthesised again from the seed, and equals the recording made in flight
    (camera frames aside: they are rendered again at the logged poses)."""
    conditions = ("oracle", "swap:Engine Start Left>Cut Engine Left@1")
    kept = run_study(tiny_spec(conditions, (0,), "failures"), tmp_path / "f", progress=False)
    every = run_study(tiny_spec(conditions, (0,), "all"), tmp_path / "a", progress=False)
    assert comparable(kept).keys() == comparable(every).keys()
    for key, row in comparable(kept).items():
        other = comparable(every)[key]
        assert {c: v for c, v in row.items() if c != "recording"} == {
            c: v for c, v in other.items() if c != "recording"
        }
        if not row["success"]:  # exported from the log: the recording made in flight
            files = [str(root / row["recording"]) for root in (tmp_path / "f", tmp_path / "a")]
            compared = subprocess.run([RERUN, "rrd", "compare", *files], capture_output=True)
            assert compared.returncode == 0, compared.stderr
    assert sum(not r["success"] for r in kept.rows.values()) >= 1


def test_a_success_links_no_recording_an_earlier_attempt_left(tmp_path):
    spec = tiny_spec(("oracle",), (0,), "failures")
    key = spec.runs()[0]
    leftover = run_directory((tmp_path / "runs").resolve(), key) / "recording.rrd"
    leftover.parent.mkdir(parents=True)
    leftover.write_bytes(b"from a run that broke")
    row = run_study(spec, tmp_path, progress=False).rows[key]
    assert row["success"] and row["recording"] is None
    assert not leftover.exists()


def test_a_study_rescored_from_its_logs_gives_the_same_results_and_report(tmp_path):
    spec = tiny_spec(seeds=(0, 1), record="failures")  # 2 scenarios x 3 conditions x 2: 12 runs
    table = run_study(dataclasses.replace(spec, time_limit_s=30.0), tmp_path, progress=False)
    assert len(table.rows) == 12
    flown = {n: (tmp_path / n).read_bytes() for n in ("results.csv", "report.md")}
    for row in table.rows.values():  # each row names the code that flew it and its log
        assert row["commit"] and len(row["log_digest"]) == 64
    # the rows are the index of the runs: what they say is computed again, not kept
    results = tmp_path / "results.csv"
    results.write_text(results.read_text().replace(",True,", ",False,"))
    (tmp_path / "report.md").unlink()
    assert main(["rescore", str(tmp_path)]) == 0
    assert {n: (tmp_path / n).read_bytes() for n in flown} == flown


def test_a_study_flown_by_other_code_is_resumed_only_to_be_rescored(tmp_path, capsys):
    spec = dataclasses.replace(tiny_spec(("oracle",), seeds=(0,)), time_limit_s=5.0)
    run_study(spec, tmp_path, progress=False)
    settings = tmp_path / "study.json"
    settings.write_text(settings.read_text().replace('"code": "', '"code": "0ther'))
    grown = dataclasses.replace(spec, seeds=(0, 1))
    with pytest.raises(ValueError, match=r"flown by code 0ther.*--rescore") as refused:
        run_study(grown, tmp_path, progress=False)
    assert "\n" not in str(refused.value)
    table = run_study(grown, tmp_path, progress=False, rescore=True)
    assert len(table.rows) == 4 and '"code": "0ther' not in settings.read_text()


def test_an_enrolment_condition_loads_its_model_in_torch(monkeypatch):
    loaded = []
    monkeypatch.setattr(worker, "load_recognizer", lambda path, engine: loaded.append(engine))
    worker.check_models(parse_conditions("model,model+enrol"), "onnxruntime")
    assert loaded == ["onnxruntime", "torch"]


def test_a_run_that_breaks_is_a_row_with_its_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((HERE / "short_rover.toml").read_text())
    spec = StudySpec(scenario_files([bad]), parse_conditions("oracle"), (0,), "none")
    bad.write_text("name = 'short-rover'\n")  # broken after planning
    table = run_study(spec, tmp_path / "out", progress=False)
    (row,) = table.rows.values()
    assert "bad.toml: missing key" in row["error"] and row["success"] is None


def test_a_study_refuses_to_resume_under_other_settings(tmp_path):
    spec = tiny_spec(("oracle",), seeds=(0,))
    run_study(dataclasses.replace(spec, time_limit_s=5.0), tmp_path, progress=False)
    with pytest.raises(ValueError, match="time-limit"):
        run_study(dataclasses.replace(spec, time_limit_s=9.0), tmp_path, progress=False)
    with pytest.raises(ValueError, match="--rule"):
        run_study(
            dataclasses.replace(spec, time_limit_s=5.0, rule="evidence"), tmp_path, progress=False
        )
    edited = tmp_path / "edited.toml"
    edited.write_text(SHORT[1].read_text())
    grown = StudySpec(
        scenario_files([edited]), parse_conditions("oracle"), (0,), "none", time_limit_s=5.0
    )
    run_study(grown, tmp_path / "other", progress=False)
    edited.write_text(SHORT[1].read_text().replace("time_limit_s = 120", "time_limit_s = 90"))
    with pytest.raises(ValueError, match="short-rover"):
        run_study(grown, tmp_path / "other", progress=False)


def test_the_study_rule_reaches_every_run(tmp_path):
    spec = dataclasses.replace(
        tiny_spec(("oracle",), seeds=(0,)), rule="evidence", time_limit_s=5.0
    )
    table = run_study(spec, tmp_path, progress=False)
    assert {row["rule"] for row in table.rows.values()} == {"evidence"}
    assert "Decision rule: evidence." in (tmp_path / "report.md").read_text()
    plain = run_study(dataclasses.replace(spec, rule=None), tmp_path / "plain", progress=False)
    assert {row["rule"] for row in plain.rows.values()} == {"agreement"}  # the scenarios'


def test_a_condition_can_name_its_rule_and_both_rules_share_one_study(tmp_path):
    assert tuple(map(str, parse_conditions("model+evidence, oracle"))) == (
        "model+evidence",
        "oracle",
    )
    spec = dataclasses.replace(
        tiny_spec(("oracle", "oracle+evidence"), seeds=(0,)), time_limit_s=5.0
    )
    table = run_study(spec, tmp_path, progress=False)
    rules = {(row["condition"], row["rule"]) for row in table.rows.values()}
    assert rules == {("oracle", "agreement"), ("oracle+evidence", "evidence")}
    assert "oracle+evidence" in (tmp_path / "report.md").read_text()


def test_conditions_are_checked_and_spelt_one_way(tmp_path):
    assert len(parse_conditions("oracle,dangerous")) > 10
    assert tuple(map(str, parse_conditions("swap:up>down, accuracy:0.90,model"))) == (
        "swap:Up>Down@1",
        "accuracy:0.9",
        "model",
    )
    with pytest.raises(ValueError, match="twice"):
        parse_conditions("swap:Up>Down,swap:UP>down@1")
    for text, message in (
        ("orcale", "unknown recognizer"),
        ("accuracy:1.5", "within"),
        ("swap:Up", "swap:A>B"),
        ("swap:Up>Sideways", "unknown gesture"),
        ("oracle,oracle", "twice"),
        (f"confusion:{tmp_path}/x.csv", "not found"),
    ):
        with pytest.raises((ValueError, FileNotFoundError), match=message):
            parse_conditions(text)


def test_study_command_reports_bad_input_clearly(tmp_path, capsys):
    code = main(
        [
            "study",
            "--scenarios",
            str(SHORT[0]),
            "--conditions",
            "acuracy:0.9",
            "--operators",
            "1",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 2 and "unknown recognizer 'acuracy:0.9'" in capsys.readouterr().err


def test_wilson_interval_and_nominal_accuracy():
    low, high = wilson_interval(10, 10)
    assert high == 1.0 and low == pytest.approx(0.7225, abs=1e-3)
    low, high = wilson_interval(5, 10)
    assert (low, high) == (pytest.approx(0.2366, abs=1e-3), pytest.approx(0.7634, abs=1e-3))
    assert all(math.isnan(v) for v in wilson_interval(0, 0))
    assert nominal_accuracy("oracle") == 1.0 and nominal_accuracy("accuracy:0.8") == 0.8
    assert nominal_accuracy("model") is None
