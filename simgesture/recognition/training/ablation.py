"""``simgesture ablate``: the study's modality ablation, one cross-validated run per sensor
combination (a sensor kind means both sides), and the F1 table. Unless the ablation is of the
baseline itself, the table ends with a row for the linear baseline on the first combination
(every sensor), under the same folds: the floor the deep model is to be read against.

A combination whose run is already in the output folder, finished with the same settings and
folds, is read back rather than trained again: an interrupted ablation resumes, and one split
across processes (``--combinations``) assembles its table in a last run over them all."""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from simgesture.atomic import write_text
from simgesture.figures.bars import bar_chart
from simgesture.recognition.model.config import BASELINE, BaselineConfig
from simgesture.recognition.training.experiment import finished_run, run_experiment
from simgesture.recognition.training.fit import EpochReport
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.types import Dataset

# As in the study: CAP = glove capacitance, then the watch's ACC, GYRO and QUAT.
COMBINATIONS: tuple[tuple[str, ...], ...] = (
    ("capa", "acc", "gyro", "quat"),
    ("capa", "acc", "gyro"),
    ("capa", "acc", "quat"),
    ("acc", "gyro", "quat"),
    ("acc", "quat"),
    ("acc", "gyro"),
    ("capa", "quat"),
    ("capa", "acc"),
    ("capa",),
    ("acc",),
    ("gyro",),
)
DEFAULT_BASELINE = BaselineConfig()


def combination_name(kinds: tuple[str, ...]) -> str:
    return "+".join(k.upper().replace("CAPA", "CAP") for k in kinds)


def parse_combinations(spec: str | None) -> tuple[tuple[str, ...], ...]:
    """Combinations by name (``CAP+ACC+GYRO+QUAT,ACC``, any case), in the study's order; all
    of them for None."""
    if spec is None:
        return COMBINATIONS
    by_name = {combination_name(kinds): kinds for kinds in COMBINATIONS}
    names = [part.strip().upper() for part in spec.split(",") if part.strip()]
    if not names:
        raise ValueError(
            f"--combinations: {spec!r} names no combination; the study's are "
            f"{', '.join(by_name)} (leave the option out for all of them)"
        )
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(
            f"--combinations: unknown {', '.join(unknown)}; the study's are {', '.join(by_name)}"
        )
    return tuple(kinds for name, kinds in by_name.items() if name in names)


def run_ablation(
    dataset: Dataset,
    spec: ExperimentSpec,
    out: str | Path,
    progress: Callable[[str, int, int, int], Callable[[EpochReport], None]] | None = None,
    combinations: tuple[tuple[str, ...], ...] = COMBINATIONS,
    baseline: BaselineConfig | None = DEFAULT_BASELINE,
) -> list[dict[str, Any]]:
    """Run every combination under ``out/<name>/``, then (with ``baseline``, for a deep
    ``spec``) the baseline on the first under ``out/baseline-<name>/``; write
    ``out/ablation.csv``, ``.md`` and the chart ``ablation.png`` (and ``.svg``)."""
    out = Path(out)
    runs = [(kinds, spec, combination_name(kinds)) for kinds in combinations]
    if baseline is not None and not isinstance(spec.config, BaselineConfig) and combinations:
        kinds = combinations[0]
        runs.append(
            (
                kinds,
                dataclasses.replace(spec, config=baseline, config_name=BASELINE),
                f"{BASELINE}-{combination_name(kinds)}",
            )
        )
    rows = []
    for kinds, run_spec, folder in runs:
        run_spec = dataclasses.replace(run_spec, modalities=",".join(kinds))
        summary = finished_run(dataset, run_spec, out / folder)
        if summary is None:
            summary = run_experiment(dataset, run_spec, out / folder, progress)
        else:
            print(f"{folder}: finished before, read back from {out / folder}", file=sys.stderr)
        rows.append(
            {
                "modalities": combination_name(kinds),
                "recognizer": run_spec.config_name,
                "streams": len(summary["modalities"]),
                "macro_f1_mean": summary["macro_f1"]["mean"],
                "macro_f1_std": summary["macro_f1"]["std"],
                "folds": len(summary["folds"]),
            }
        )
        _write_tables(out, rows, spec)  # after each run: an interrupted ablation keeps its rows
    return rows


def _write_tables(out: Path, rows: list[dict[str, Any]], spec: ExperimentSpec) -> None:
    out.mkdir(parents=True, exist_ok=True)
    lines = ["modalities,recognizer,streams,macro_f1_mean,macro_f1_std,folds"]
    lines += [
        f"{r['modalities']},{r['recognizer']},{r['streams']},{r['macro_f1_mean']:.4f},"
        f"{r['macro_f1_std']:.4f},{r['folds']}"
        for r in rows
    ]
    write_text(out / "ablation.csv", "\n".join(lines) + "\n")
    split = spec.split if not spec.test else "explicit " + ",".join(spec.test)
    md = [
        f"# Modality ablation ({split}, {spec.config_name}, {spec.config.fusion} fusion)",
        "",
        "| modalities | recogniser | streams | macro F1 (mean ± std) | folds |",
        "|---|---|---|---|---|",
    ]
    md += [
        f"| {r['modalities']} | {r['recognizer']} | {r['streams']} | "
        f"{r['macro_f1_mean']:.3f} ± {r['macro_f1_std']:.3f} | {r['folds']} |"
        for r in rows
    ]
    write_text(out / "ablation.md", "\n".join(md) + "\n")
    bar_chart(
        [f"{r['modalities']} ({r['recognizer']})" for r in rows],
        [r["macro_f1_mean"] for r in rows],
        [r["macro_f1_std"] for r in rows],
        f"Modality ablation: {split}, {spec.config.fusion} fusion\n"
        "macro F1 over the folds (mean ± std)",
        out / "ablation.png",
        value_label="held-out macro F1",
        highlight=[r["recognizer"] == BASELINE for r in rows],
    )
