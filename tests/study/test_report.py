"""The study's report from a small hand-made results table: no missions flown."""

import math

import numpy as np

from simgesture.missions.scoring import SCORE_FIELDS
from simgesture.study.report import write_report
from simgesture.study.report.conditions import short_names
from simgesture.study.report.measures import command_accuracy, measured


def row(scenario, condition, seed, success, time=None, accuracy=1.0, **terms):
    values = dict.fromkeys(SCORE_FIELDS)
    values.update(
        {
            "scenario": scenario,
            "recognizer": condition,
            "rule": "agreement",
            "seed": seed,
            "success": success,
            "time_to_complete_s": time,
            "recognition_accuracy": accuracy,
            "recall": accuracy,
            "airborne_disarm_attempts": 0,
            "unintended_brake_releases": 0,
            "collisions": 0,
            "geofence_breaches": 0,
            "unintended_commands": 0,
            "commands_accepted": 10,
            "goals_completed": 1,
            "goals_total": 2,
        }
    )
    values.update(terms)
    return {**values, "condition": condition, "error": None, "recording": None}


def table():
    """Two scenarios; oracle and accuracy:0.7 over three seeds, a model over two, a swap."""
    rows = []
    for scenario in ("quad", "rover"):
        rows += [row(scenario, "oracle", s, True, 40.0 + s) for s in range(3)]
        rows += [
            row(scenario, "accuracy:0.7", 0, True, 55.0, 0.75, unintended_commands=1),
            row(scenario, "accuracy:0.7", 1, False, None, 0.6, collisions=2, unintended_commands=4),
            row(
                scenario,
                "accuracy:0.7",
                2,
                True,
                61.0,
                0.7,
                geofence_breaches=1,
                unintended_commands=3,
            ),
        ]
        rows += [row(scenario, "model", s, s == 0, 50.0 if s == 0 else None, 0.9) for s in range(2)]
        rows.append(row(scenario, "swap:Straight>Stop@1", 0, False, None, 0.5))
    rows[-1]["unintended_brake_releases"] = 3  # rover's swap
    rows[0]["airborne_disarm_attempts"] = 1  # quad's oracle, seed 0
    rows.append({**row("rover", "oracle", 9, None), "error": "broke"})  # not counted
    return rows


def line(text, *starts):
    return next(ln for ln in text.splitlines() if ln.startswith("| " + " | ".join(starts)))


def test_the_report_saves_every_figure_as_png_and_svg(tmp_path):
    write_report(table(), tmp_path)
    for name in ("success", "time", "accuracy"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
        svg = (tmp_path / f"{name}.svg").read_text()
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    report = (tmp_path / "report.md").read_text()
    assert "![time to complete](time.png)" in report


def test_the_report_counts_safety_events_per_condition_and_scenario(tmp_path):
    report = write_report(table(), tmp_path).read_text()
    safety = report.split("## Safety events")[1]
    cells = line(safety, "oracle").split(" | ")
    # 6 runs (the broken one left out); 1 airborne disarm attempt, nothing else
    assert cells[1:6] == ["6", "1 (0.17)", "0 (0.00)", "0 (0.00)", "0 (0.00) |"]
    cells = line(safety, "accuracy:0.7").split(" | ")
    assert cells[1:6] == ["6", "0 (0.00)", "0 (0.00)", "4 (0.67)", "2 (0.33) |"]
    cells = line(safety, "swap:Straight>Stop@1").split(" | ")
    assert cells[1:3] == ["2", "0 (0.00)"] and cells[3] == "3 (1.50)"
    per_scenario = safety.split("Per scenario:")[1]
    assert line(per_scenario, "rover", "swap:Straight>Stop@1").split(" | ")[4] == "3 (3.00)"
    assert line(per_scenario, "quad", "accuracy:0.7").split(" | ")[2:7] == [
        "3",
        "0 (0.00)",
        "0 (0.00)",
        "2 (0.67)",
        "1 (0.33) |",
    ]


def test_the_report_gives_n_and_the_spread_of_the_time_to_complete(tmp_path):
    report = write_report(table(), tmp_path).read_text()
    success = report.split("## Mission success")[1]
    assert "(n=3)" in line(success, "quad") and "(n=6)" in line(success, "**all**")
    times = line(report, "accuracy:0.7", "58.0").split(" | ")
    assert times[1] == "58.0 [55.0, 61.0] (n=4)"  # 55, 55, 61, 61: two per scenario
    # 10 commands each, 1, 4 and 3 unintended in each scenario: 16 of 60
    assert times[2] == f"{1 - 16 / 60:.3f} (n=60)"
    assert "| quad | 41.0 [40.5, 41.5] (n=3) | 58.0 [56.5, 59.5] (n=2) |" in report


def test_a_run_with_no_accepted_command_counts_in_the_accuracy_and_is_shown():
    rows = [
        row("a", "model", 0, True, accuracy=0.5, commands_accepted=4, unintended_commands=2),
        row("a", "model", 1, False, accuracy=None, recall=0.0, commands_accepted=0),
        row("a", "model", 2, True, accuracy=1.0, commands_accepted=6, unintended_commands=0),
    ]
    assert command_accuracy(rows) == (0.8, 10, 1)  # 8 of 10 commands; 1 run accepted none
    assert math.isnan(command_accuracy([])[0])
    recall = measured(rows, "recall")  # the figure's axis: the silent run is at 0, not dropped
    assert (recall.mean, recall.runs, recall.without) == (0.5, 3, 0)
    assert measured([*rows, row("a", "model", 3, True, recall=math.nan)], "recall").without == 1


def test_the_report_shows_a_run_that_accepted_no_command(tmp_path):
    rows = [
        row("a", "model", 0, True, 30.0, commands_accepted=4, unintended_commands=1),
        row("a", "model", 1, False, accuracy=None, recall=0.0, commands_accepted=0),
    ]
    report = write_report(rows, tmp_path).read_text()
    assert "| model | 30.0 [30.0, 30.0] (n=1) | 0.750 (n=4; 1 runs accepted none) |" in report
    gestures = report.split("### The operator's gestures in the loop")[1]
    assert line(gestures, "model").split(" | ")[2] == "0.500 ± 0.500 (n=2)"


def test_the_report_pools_latencies_false_activations_and_the_levenshtein_accuracy(tmp_path):
    rows = [
        row(
            "a",
            "model",
            seed,
            True,
            30.0,
            latencies_from_end_s=latencies,
            false_activations=fa,
            null_time_s=null_s,
            gestures_performed=performed,
            command_edit_distance=distance,
        )
        for seed, (latencies, fa, null_s, performed, distance) in enumerate(
            [((-1.0, 0.5), 1, 1800.0, 4, 1), ((2.0,), 0, 0.0, 6, 3), (None, 2, 1800.0, 10, 0)]
        )
    ]
    report = write_report(rows, tmp_path).read_text()
    cells = line(report.split("### The operator's gestures in the loop")[1], "model").split(" | ")
    assert cells[7] == "3.0 (1.00 h)"  # 3 false activations in 1 h of Null
    median, p95 = np.percentile([-1.0, 0.5, 2.0], [50, 95])
    assert cells[8] == f"{median:.2f} / {p95:.2f} (n=3)"
    assert cells[9] == f"{1 - 4 / 20:.3f} |"


def test_a_condition_naming_a_file_is_shown_by_the_file_s_name_where_unambiguous(tmp_path):
    onnx, pt = "model:/runs/deploy/compact.onnx", "model:/runs/a/checkpoint.pt+evidence"
    twins = "model:/runs/b/checkpoint.pt"  # shares its file name with no other: shortened
    ambiguous = ["confusion:/x/m.csv", "confusion:/y/m.csv"]
    names = short_names([onnx, pt, twins, *ambiguous, "oracle", "accuracy:0.7"])
    assert names[onnx] == "model:compact.onnx"
    assert names[pt] == "model:checkpoint.pt+evidence" and names[twins] == "model:checkpoint.pt"
    assert [names[c] for c in ambiguous] == ambiguous  # the same short name: kept whole
    assert names["oracle"] == "oracle" and names["accuracy:0.7"] == "accuracy:0.7"
    rows = [row("quad", onnx, s, True, 50.0) for s in range(2)]
    report = write_report(rows + table(), tmp_path).read_text()
    assert f"- `model:compact.onnx`: `{onnx}`" in report  # the full spelling, once
    assert line(report, "quad", "100 %")  # the tables carry the short name
    assert "| model:compact.onnx |" in report and f"| {onnx} |" not in report


def test_the_report_lists_operators_worst_first_with_what_the_loop_suspected(tmp_path):
    rows = [
        row("a", "model", 1, True),
        row("b", "model", 1, True),
        row("a", "model", 2, False, diagnosed_not_understood=2, suspected_cause="side convention"),
        row("b", "model", 2, True),
        row("a", "model", 3, False, diagnosed_not_understood=1, suspected_cause="sensor"),
        row("b", "model", 3, False),
    ]
    report = write_report(rows, tmp_path).read_text()
    section = report[report.index("## Operators by success") :]
    order = [ln.split(" | ")[1] for ln in section.splitlines() if ln.startswith("| model |")]
    assert order == ["3", "2", "1"]  # 0/2, 1/2, 2/2
    assert line(section, "model", "2").endswith("| 2 | side convention | a |")
    assert line(section, "model", "3").endswith("| sensor | a, b |")


def test_a_faults_axis_gets_success_per_recogniser_and_fault_set_and_its_figure(tmp_path):
    attention = "model:/runs/att/checkpoint.pt"
    rows = []
    for recognizer, lost in (("model", (True, False)), (attention, (False, False))):
        rows += [row("quad", recognizer, s, True, 50.0) for s in range(2)]
        rows += [
            row("quad", f"{recognizer}|drop:watch_left@0", s, ok, 60.0 if ok else None, 0.4)
            for s, ok in enumerate(lost)
        ]
    rows[-1]["geofence_breaches"] = 1
    report = write_report(rows, tmp_path).read_text()
    assert (tmp_path / "faults.png").is_file() and (tmp_path / "faults.svg").is_file()
    section = report.split("## Sensor faults", 1)[1]
    assert line(section, "model", "none", "100 % [34, 100] (n=2)", "1.000")
    assert line(section, "model", "drop:watch_left@0", "50 % [9, 91] (n=2)", "0.400")
    # the file's short name keeps its faults, so the two conditions stay apart
    assert line(section, "model:checkpoint.pt", "drop:watch_left@0", "0 % [0, 66] (n=2)")
    assert line(section, "model:checkpoint.pt", "drop:watch_left@0").endswith("| 1 |")
    assert "| model:checkpoint.pt|drop:watch_left@0 |" in report  # the success table's column


def test_a_study_without_faults_has_no_fault_section(tmp_path):
    report = write_report(table(), tmp_path).read_text()
    assert "## Sensor faults" not in report and not (tmp_path / "faults.png").exists()
