"""How recognition and the closed loop grow with the number of training participants.

For each count N, the recogniser is trained on the first N training participants of one
dataset (the same validation participant and the same held-out test participants for every N,
the same schedule), then tested offline on the held-out participants (macro F1) and in the loop
(a study of the given scenarios and seeds). ``curve.csv``, ``curve.md`` and ``curve.png`` hold
the results; each N keeps its training run and study under ``N<count>/``, and a rerun reuses
the training runs and study rows already there.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from simgesture.atomic import save_figure, write_csv, write_text
from simgesture.missions.recognizers import RecognizerChoice, RecognizerKind
from simgesture.recognition.training.experiment import run_experiment
from simgesture.recognition.training.spec import ExperimentSpec
from simgesture.streams.types import Dataset
from simgesture.study.plan import Condition, StudySpec
from simgesture.study.report.rates import success_rate


@dataclass(frozen=True)
class CurvePoint:
    participants: int
    macro_f1: float
    null_rejection_auroc: float
    missions: int
    successes: int
    recall: float | None  # mean in-loop recall over the missions, where the score has it

    @property
    def success(self) -> float:
        return self.successes / self.missions if self.missions else float("nan")


def training_participants(
    dataset: Dataset, test: list[str], count: int, validation: int = 1
) -> list[str]:
    """The ``validation`` participants (the first ones not tested on, as ``--test`` folds
    choose) and the next ``count`` as training participants, plus the test participants."""
    people = sorted({s.participant for s in dataset.sessions})
    rest = [p for p in people if p not in test]
    if count < 1 or count + validation > len(rest):
        raise ValueError(
            f"{count} training participants asked for; the dataset has "
            f"{len(rest) - validation} besides the test and validation ones"
        )
    return [*rest[: count + validation], *test]


def population_curve(
    dataset: Dataset,
    spec: ExperimentSpec,
    counts: list[int],
    study: StudySpec | None,
    out: Path,
    workers: int = 1,
    progress: Callable | None = None,
) -> list[CurvePoint]:
    """Train, test and fly one recogniser per participant count; write the curve."""
    from simgesture.study.runner import run_study

    if not spec.test:
        raise ValueError("the curve needs explicit held-out test participants (--test)")
    points = []
    for count in counts:
        folder = out / f"N{count:02d}"
        chosen = training_participants(dataset, spec.test, count, spec.validation_participants)
        summary = _trained(
            dataset, dataclasses.replace(spec, participants=chosen), folder / "train", progress
        )
        fold = summary["folds"][0]
        rows: list[dict] = []
        if study is not None:
            checkpoint = (folder / "train" / "folds" / fold["fold"] / "checkpoint.pt").resolve()
            condition = Condition(RecognizerChoice(RecognizerKind.MODEL, checkpoint))
            table = run_study(
                dataclasses.replace(study, conditions=(condition,)),
                folder / "study",
                workers=workers,
            )
            rows = list(table.rows.values())
        rate = success_rate(rows)
        recalls = [r["recall"] for r in rows if r.get("recall") is not None]
        points.append(
            CurvePoint(
                count,
                _number(fold["macro_f1"]),
                _number(fold["null_rejection_auroc"]),
                rate.runs,
                rate.successes,
                sum(recalls) / len(recalls) if recalls else None,
            )
        )
        _write(points, out)
    return points


def _number(value: float | None) -> float:
    """A figure of ``metrics.json``, where JSON has null for NaN."""
    return float("nan") if value is None else float(value)


def _trained(dataset: Dataset, spec: ExperimentSpec, out: Path, progress: Callable | None) -> dict:
    """The training run's summary: read back when ``out`` already holds this very run (an
    interrupted curve resumes), else trained now."""
    done = out / "metrics.json"
    if done.is_file():
        summary = json.loads(done.read_text())
        folds = summary.get("folds") or [{}]
        used = {
            k.split("/", 1)[0]
            for key in ("train_sessions", "validation_sessions", "test_sessions")
            for k in folds[0].get(key, [])
        }
        if used == set(spec.participants or ()):
            return summary
    return run_experiment(dataset, spec, out, progress)


def _write(points: list[CurvePoint], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    header = [
        "participants",
        "macro_f1",
        "null_rejection_auroc",
        "missions",
        "successes",
        "success",
        "recall",
    ]
    write_csv(
        out / "curve.csv",
        [
            header,
            *(
                [
                    p.participants,
                    f"{p.macro_f1:.4f}",
                    f"{p.null_rejection_auroc:.4f}",
                    p.missions,
                    p.successes,
                    f"{p.success:.3f}",
                    "" if p.recall is None else f"{p.recall:.3f}",
                ]
                for p in points
            ),
        ],
    )
    lines = [
        "| training participants | held-out macro F1 | Null AUROC | missions succeeded "
        "| in-loop recall |",
        "|---|---|---|---|---|",
    ]
    for p in points:
        recall = "–" if p.recall is None else f"{p.recall:.2f}"
        lines.append(
            f"| {p.participants} | {p.macro_f1:.3f} | {p.null_rejection_auroc:.3f} | "
            f"{p.successes}/{p.missions} ({100 * p.success:.0f} %) | {recall} |"
        )
    write_text(out / "curve.md", "\n".join(lines) + "\n")
    _figure(points, out / "curve.png")


def _figure(points: list[CurvePoint], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from simgesture.study.report.rates import wilson_interval

    counts = [p.participants for p in points]
    fig, ax = plt.subplots(figsize=(6, 4.6), constrained_layout=True)
    ax.plot(counts, [p.macro_f1 for p in points], "o-", label="held-out macro F1 (offline)")
    flown = [p for p in points if p.missions]
    if flown:
        rates = [p.success for p in flown]
        bounds = [wilson_interval(p.successes, p.missions) for p in flown]
        ax.errorbar(
            [p.participants for p in flown],
            rates,
            yerr=[
                [r - lo for r, (lo, _) in zip(rates, bounds, strict=True)],
                [hi - r for r, (_, hi) in zip(rates, bounds, strict=True)],
            ],
            fmt="s--",
            capsize=3,
            label=f"missions succeeded (n = {flown[0].missions} each, Wilson 95 %)",
        )
    ax.set_xscale("log", base=2)
    ax.set_xticks(counts, [str(c) for c in counts])
    ax.set_xlabel("training participants")
    ax.set_ylim(0, 1.02)
    ax.set_ylabel("fraction")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=1, frameon=False)
    save_figure(fig, path, dpi=120)
    plt.close(fig)
