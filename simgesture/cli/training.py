"""``simgesture train``, ``enrol``, ``ablate`` and ``curve``: experiments on a dataset."""

from __future__ import annotations

import argparse
import sys

from simgesture.cli.common import (
    HelpWithDefaults,
    add_force_argument,
    add_participants_argument,
    add_renamed,
    names,
    owned,
    worker_count,
)
from simgesture.cli.missions import add_study_arguments, study_spec
from simgesture.cli.progress import FoldProgress
from simgesture.cli.reading import read_dataset, timing_limit
from simgesture.recognition.data.windows import WindowSettings


def read_experiment_data(args: argparse.Namespace):
    """The dataset of ``train``, ``ablate`` or ``curve``, under their reading flags."""
    return read_dataset(args.data, args.max_gap, args.rate_tolerance, args.skip_bad_sessions)


def experiment_spec(args: argparse.Namespace, modalities: str | None = None):
    import dataclasses

    from simgesture.recognition.model.config import named_config
    from simgesture.recognition.training.enrolment import MIN_TRIALS
    from simgesture.recognition.training.fit import TrainSettings
    from simgesture.recognition.training.spec import ExperimentSpec

    try:
        config = named_config(args.config, args.fusion, args.null_class)
    except ValueError as error:
        raise ValueError(f"--config {args.config}: {error}") from None
    if args.device_dropout is not None:
        if args.config == "baseline":
            raise ValueError("--device-dropout: the baseline has no training mask to drop from")
        try:
            config = dataclasses.replace(config, device_dropout=args.device_dropout)
        except ValueError as error:
            raise ValueError(f"--device-dropout: {error}") from None
    enrol = getattr(args, "enrol", 0)
    if enrol and enrol < MIN_TRIALS:
        raise ValueError(
            f"--enrol: 0 (none) or at least {MIN_TRIALS} trials per class, got {enrol}"
        )
    try:
        window = WindowSettings(args.window, args.step, args.label_coverage)
    except ValueError as error:
        raise ValueError(f"--window, --step, --label-coverage: {error}") from None
    return ExperimentSpec(
        split=args.split,
        test=args.test,
        config=config,
        config_name=args.config,
        modalities=modalities if modalities is not None else args.modalities,
        window=window,
        train=TrainSettings.for_schedule(
            args.schedule,
            max_epochs=args.epochs,
            patience=args.patience,
            batch_size=args.batch_size,
            learning_rate=args.lr,
            seed=args.seed,
            device=args.device,
        ),
        folds=args.folds,
        participants=args.participants,
        validation_participants=args.validation_participants,
        enrol_trials=enrol,
        floor=getattr(args, "floor", "off"),
    )


def _train(args: argparse.Namespace) -> int:
    from simgesture.recognition.training.experiment import run_experiment

    spec = experiment_spec(args)  # every option checked before the data are read
    with owned(args, "train", args.out):
        summary = run_experiment(read_experiment_data(args), spec, args.out, FoldProgress)
    f1 = summary["macro_f1"]
    print(
        f"{summary['split']} {summary['config']} {summary['fusion']}: macro F1 "
        f"{f1['mean']:.3f} ± {f1['std']:.3f} over {len(summary['folds'])} folds "
        f"-> {args.out}/metrics.json"
    )
    figures = [
        f"{rule} accuracy {summary[f'segment_{rule}_accuracy']['mean']:.3f}, macro F1 "
        f"{summary[f'segment_{rule}_macro_f1']['mean']:.3f}"
        for rule in ("vote", "evidence")
    ]
    print(
        f"segments ({summary['segments']}): {'; '.join(figures)} "
        f"-> {args.out}/predictions_segments.csv"
    )
    return 0


def _enrol(args: argparse.Namespace) -> int:
    from simgesture.recognition.model.checkpoint import Recognizer
    from simgesture.recognition.training.enrolment import MIN_TRIALS
    from simgesture.recognition.training.enrolment_eval import evaluate_enrolment, write_enrolment
    from simgesture.recognition.training.folds import select_participants

    if args.trials < MIN_TRIALS:
        raise ValueError(
            f"--trials: at least {MIN_TRIALS} (the guard cross-fits), got {args.trials}"
        )
    recognizer = Recognizer.load(args.checkpoint)
    with owned(args, "enrol", args.out):
        dataset = read_dataset(args.data)
        dataset = select_participants(dataset, args.participants)  # unknown names: an error
        # in the order given (each once), else every participant in sorted order
        people = list(
            dict.fromkeys(args.participants or sorted(s.participant for s in dataset.sessions))
        )
        rows = evaluate_enrolment(
            recognizer,
            dataset,
            people,
            args.trials,
            progress=lambda line: print(line, file=sys.stderr),
        )
        summary = write_enrolment(args.out, rows, args.trials)
    print(
        f"{summary['participants']} people, {args.trials} trials per class: macro F1 mean "
        f"{summary['macro_f1_without_mean']:.3f} -> {summary['macro_f1_with_mean']:.3f}, worst "
        f"{summary['macro_f1_without_worst']:.3f} -> {summary['macro_f1_with_worst']:.3f}; "
        f"evidence accuracy mean {summary['evidence_accuracy_without_mean']:.3f} -> "
        f"{summary['evidence_accuracy_with_mean']:.3f}; adapted {summary['accepted']} of "
        f"{summary['participants']} -> {args.out}/enrolment.csv"
    )
    return 0


def _curve(args: argparse.Namespace) -> int:
    from pathlib import Path

    from simgesture.study.population import population_curve

    counts = [int(c) for c in args.counts.split(",") if c.strip()]
    study = study_spec(args, None) if args.scenarios else None
    spec = experiment_spec(args)
    with owned(args, "curve", args.out, ignore=("counts",), resumes=True):  # counts add up
        points = population_curve(
            read_experiment_data(args),
            spec,
            counts,
            study,
            Path(args.out),
            worker_count(args.workers),
            progress=FoldProgress,
        )
    for p in points:
        print(
            f"{p.participants:3d} participants: macro F1 {p.macro_f1:.3f}, missions "
            f"{p.successes}/{p.missions}"
        )
    print(f"curve written to {args.out}/curve.md, curve.csv, curve.png")
    return 0


def _ablate(args: argparse.Namespace) -> int:
    from simgesture.recognition.model.config import BaselineConfig
    from simgesture.recognition.training.ablation import parse_combinations, run_ablation

    combinations = parse_combinations(args.combinations)
    # rows of other combinations add up in one folder, each read back when it is there
    spec = experiment_spec(args, modalities="")
    with owned(args, "ablate", args.out, ignore=("combinations", "no_baseline"), resumes=True):
        rows = run_ablation(
            read_experiment_data(args),
            spec,
            args.out,
            progress=FoldProgress,
            combinations=combinations,
            baseline=None if args.no_baseline else BaselineConfig(),
        )
    for row in rows:
        print(
            f"{row['modalities']:22s} {row['recognizer']:9s} macro F1 "
            f"{row['macro_f1_mean']:.3f} ± {row['macro_f1_std']:.3f}"
        )
    print(f"table written to {args.out}/ablation.md")
    return 0


def _add_modalities_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--modalities",
        default=None,
        help="stream ids (watch_left.acc) or sensor kinds (acc), "
        "comma-separated (default: every stream of the dataset)",
    )


def add_experiment_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    parser.add_argument(
        "--max-gap",
        type=timing_limit("max_gap_s"),
        default=None,
        metavar="S",
        help="longest interval between a device's samples that is filled, s "
        "(default: the manifest's max_gap_s, else 0.25)",
    )
    parser.add_argument(
        "--rate-tolerance",
        type=timing_limit("rate_tolerance"),
        default=None,
        metavar="F",
        help="how far a session's measured sample rate may be from rate_hz, a "
        "fraction (default: the manifest's rate_tolerance, else 0.2)",
    )
    parser.add_argument(
        "--skip-bad-sessions",
        action="store_true",
        help="leave out each session the reader rejects, with its reason, "
        "instead of stopping at the first",
    )
    parser.add_argument(
        "--split",
        choices=["loso", "lopo"],
        default="lopo",
        help="cross-validation folds: lopo leaves one participant out, loso one session",
    )
    parser.add_argument(
        "--test",
        type=names,
        default=None,
        metavar="P02,P04",
        help="explicit split: these test participants, comma-separated; default: the --split folds",
    )
    parser.add_argument(
        "--fusion",
        choices=["llr", "attention"],
        default=None,
        help="deep configs only (default: llr)",
    )
    parser.add_argument(
        "--config",
        choices=["compact", "paper", "baseline"],
        default="compact",
        help="baseline: per-channel window statistics and logistic regression, "
        "C chosen on validation (no epochs, schedule or device)",
    )
    parser.add_argument(
        "--null-class",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="deep configs: one more output, Null, trained on the windows of "
        "no gesture (default: on for compact, off for paper, the study's)",
    )
    parser.add_argument(
        "--device-dropout",
        type=float,
        default=None,
        metavar="P",
        help="deep configs: in training, hide each device (a watch's streams, a glove) "
        "with chance P per window, so the model learns to decide without it "
        "(default: the config's, 0)",
    )
    parser.add_argument(
        "--window", type=float, default=WindowSettings.length_s, help="window length, s"
    )
    parser.add_argument("--step", type=float, default=WindowSettings.step_s, help="window step, s")
    parser.add_argument(
        "--label-coverage",
        type=float,
        default=WindowSettings.threshold,
        metavar="F",
        help="the fraction of a window a class must cover for the window to be labelled with it",
    )
    add_renamed(parser, "--threshold", "--label-coverage", float)
    parser.add_argument(
        "--schedule",
        choices=["fast", "paper"],
        default="fast",
        help="fast: batch 128, one-cycle to lr 3e-3 over 40 epochs; paper: the "
        "study's batch 32 at a constant lr 1e-4 for up to 150 epochs",
    )
    parser.add_argument(
        "--epochs", type=int, default=None, help="most epochs (default: the schedule's, 40 or 150)"
    )
    parser.add_argument(
        "--patience",
        type=int,
        default=None,
        help="epochs without a better validation F1 before stopping "
        "(default: the schedule's, 10 or 20)",
    )
    parser.add_argument(
        "--batch-size", type=int, default=None, help="default: the schedule's, 128 or 32"
    )
    parser.add_argument(
        "--lr",
        type=float,
        default=None,
        help="(peak) learning rate (default: the schedule's, 3e-3 or 1e-4)",
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of initialisation, shuffling and sampling"
    )
    parser.add_argument("--device", default="auto", help="auto (CUDA when present), cpu, cuda")
    parser.add_argument(
        "--folds",
        type=names,
        default=None,
        metavar="P01,P02",
        help="run only these folds, comma-separated (default: all)",
    )
    parser.add_argument(
        "--validation-participants",
        type=int,
        default=1,
        help="with --test: validate (early stopping, operating points) on "
        "this many of the other participants, the first in sorted order",
    )
    add_participants_argument(parser)
    parser.add_argument("--out", required=True, help="output folder")


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's subcommands to ``commands``."""
    train = commands.add_parser(
        "train",
        help="cross-validated training of the fused recogniser on a dataset",
        formatter_class=HelpWithDefaults,
    )
    add_experiment_arguments(train)
    _add_modalities_argument(train)
    train.add_argument(
        "--floor",
        choices=("auto", "choose", "off"),
        default="auto",
        help="also fit the baseline in each fold and keep whichever decides the validation "
        "trials better (per-trial accuracy of accumulated evidence; the baseline on a tie): "
        "choose, always; auto, "
        "when 5 or fewer people train (small data); off, never",
    )
    train.add_argument(
        "--enrol",
        type=int,
        default=0,
        metavar="K",
        help="also score each test person with and without enrolment: their first K trials "
        "of each class adapt the recogniser, the rest are scored (enrolment.csv, .png)",
    )
    add_force_argument(train)
    train.set_defaults(handler=_train)

    enrol = commands.add_parser(
        "enrol",
        help="per person of a dataset, a checkpoint's macro F1 with and without enrolment",
        formatter_class=HelpWithDefaults,
    )
    enrol.add_argument("checkpoint", help="a recogniser checkpoint (.pt)")
    enrol.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    enrol.add_argument("--out", required=True, help="folder for enrolment.csv, .json and .png")
    add_participants_argument(enrol, use="enrol and score")
    enrol.add_argument(
        "--trials", type=int, default=2, help="trials of each class that adapt (at least 2)"
    )
    add_force_argument(enrol)
    enrol.set_defaults(handler=_enrol)

    ablate = commands.add_parser(
        "ablate",
        help="the study's modality ablation: one run per sensor combination",
        formatter_class=HelpWithDefaults,
    )
    add_experiment_arguments(ablate)
    ablate.add_argument(
        "--combinations",
        default=None,
        help="the sensor combinations to run, comma-separated "
        "(CAP+ACC+GYRO+QUAT,ACC,...; default: the study's 11)",
    )
    ablate.add_argument(
        "--no-baseline",
        action="store_true",
        help="leave out the table's last row: the linear baseline on every "
        "sensor, under the same folds",
    )
    add_force_argument(ablate)
    ablate.set_defaults(handler=_ablate)

    curve = commands.add_parser(
        "curve",
        help="held-out macro F1 and mission success against training participants",
        formatter_class=HelpWithDefaults,
    )
    add_experiment_arguments(curve)
    _add_modalities_argument(curve)
    curve.add_argument(
        "--counts",
        default="6,12,24,40",
        help="training participant counts, comma-separated (each must leave "
        "the test and validation participants out)",
    )
    add_study_arguments(curve, required=False)
    add_force_argument(curve)
    curve.set_defaults(handler=_curve)
