"""``simgesture results-table``: runs side by side, over all their folds or the same ones."""

import json

from simgesture.cli import main as cli_main


def write_run(folder, split, fusion, f1s):
    folds = [
        {
            "fold": f"P0{i + 1}",
            "macro_f1": f1,
            "macro_precision": f1,
            "macro_recall": f1,
            "null_rejection_auroc": None,
            "segment_vote_macro_f1": f1,
            "segment_evidence_macro_f1": f1,
        }
        for i, f1 in enumerate(f1s)
    ]
    folder.mkdir()
    (folder / "metrics.json").write_text(
        json.dumps({"split": split, "config": "compact", "fusion": fusion, "folds": folds})
    )


def test_runs_side_by_side_over_all_or_the_named_folds(tmp_path, capsys):
    write_run(tmp_path / "a", "lopo", "llr", [0.9, 0.7])
    write_run(tmp_path / "b", "lopo", "attention", [0.5, 0.5, 0.8])
    assert cli_main(["results-table", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| run | split | recogniser | fusion | folds | macro F1 |")
    assert lines[2].startswith("| a | lopo | compact | llr | 2 | 0.800 ± 0.100 |")
    assert "| – |" in lines[2]  # no finite Null AUROC: a dash, not nan
    assert lines[3].startswith("| b | lopo | compact | attention | 3 | 0.600 ± 0.141 |")
    assert cli_main(["results-table", str(tmp_path / "b"), "--folds", "P01,P02"]) == 0
    assert "| b | lopo | compact | attention | 2 | 0.500 ± 0.000 |" in capsys.readouterr().out


def test_a_missing_run_or_fold_is_named(tmp_path, capsys):
    write_run(tmp_path / "a", "lopo", "llr", [0.9])
    assert cli_main(["results-table", str(tmp_path / "none")]) == 2
    assert "none: no metrics.json" in capsys.readouterr().err
    assert cli_main(["results-table", str(tmp_path / "a"), "--folds", "P01,P09"]) == 2
    assert "a: has no fold P09" in capsys.readouterr().err
