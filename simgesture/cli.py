"""The ``simgesture`` command."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence

from simgesture.study.interrupt import StudyInterrupted

MAX_SEEDS = 100_000  # per scenario and condition
MAX_WORKERS = 256
MAX_CAMERA_FPS = 30.0  # the onboard camera's frames per second in a recording


def _bench(args: argparse.Namespace) -> int:
    from simgesture.benchmarks import enrolment, envs, mission, recognizer, study, synth

    benches: dict[str, Callable[[list[str]], object]] = {
        "envs": envs.main,
        "enrolment": enrolment.main,
        "synth": synth.main,
        "recognizer": recognizer.main,
        "mission": mission.main,
        "study": study.main,
    }
    benches[args.target](args.rest)
    return 0


# Arguments that never change what a command writes into its --out folder.
_NOT_SETTINGS = ("out", "force", "handler", "command", "workers", "backend", "ray_address")
_PATH_SETTINGS = ("data", "scenario", "scenarios")


def _owned(
    args: argparse.Namespace,
    command: str,
    out,
    ignore: tuple[str, ...] = (),
    resumes: bool = False,
    **extra: object,
):
    """Claim ``out`` for ``command`` with the settings its arguments give
    (``simgesture.outputs.claim``); files the arguments name are given as absolute paths."""
    from pathlib import Path

    from simgesture.outputs import claim

    settings = {
        k: v for k, v in vars(args).items() if k not in (*_NOT_SETTINGS, *ignore) and v is not None
    }
    for key in _PATH_SETTINGS:
        if isinstance(settings.get(key), str):
            settings[key] = str(Path(settings[key]).resolve())
        elif isinstance(settings.get(key), list):
            settings[key] = [str(Path(p).resolve()) for p in settings[key]]
    return claim(out, command, {**settings, **extra}, force=args.force, resumes=resumes)


def _synth(args: argparse.Namespace) -> int:
    from simgesture.streams.synth import synthesize_dataset

    with _owned(args, "synth", args.out):
        synthesize_dataset(args.out, args.participants, args.sessions, args.seed)
    print(
        f"dataset written to {args.out}/ "
        f"({args.participants} participants x {args.sessions} sessions)"
    )
    return 0


def _import_dataset(args: argparse.Namespace) -> int:
    from simgesture.datasets import import_dataset
    from simgesture.streams.recorded import discover_sessions, read_manifest

    with _owned(args, "import-dataset", args.out):
        root = import_dataset(args.name, args.out)
    manifest = read_manifest(root)
    keys = discover_sessions(root, manifest)
    people = sorted({p for p, _ in keys})
    print(
        f"dataset {manifest.name!r} written to {root}/ ({len(people)} participants, "
        f"{len(keys)} sessions, {len(manifest.classes)} classes, streams "
        f"{', '.join(manifest.stream_ids)})"
    )
    return 0


def _scenario_file(name: str):
    """A scenario path, or the name of a shipped one (``quadrotor_waypoints``)."""
    from pathlib import Path

    from simgesture.paths import scenario_path

    path = Path(name)
    if path.suffix == ".toml" or path.exists():
        return path
    shipped = scenario_path(f"{name}.toml")
    if not shipped.is_file():
        available = sorted(p.stem for p in scenario_path().glob("*.toml"))
        raise FileNotFoundError(
            f"no scenario {name!r}: give a .toml path or one of {', '.join(available)}"
        )
    return shipped


# The MissionScore fields `simgesture run` prints, in this order (score.json has them all).
RUN_SUMMARY = (
    "scenario",
    "recognizer",
    "rule",
    "seed",
    "success",
    "goals_completed",
    "goals_total",
    "time_to_complete_s",
    "collisions",
    "geofence_breaches",
    "commands_accepted",
    "unintended_commands",
    "recognition_accuracy",
    "gestures_performed",
    "gestures_accepted_intended",
    "gestures_accepted_other",
    "gestures_corrected",
    "gestures_missed",
    "misreadings",
    "recall",
    "false_activations",
    "false_activations_per_null_hour",
    "median_latency_from_end_s",
    "p95_latency_from_end_s",
    "levenshtein_accuracy",
    "mean_latency_from_onset_s",
    "pending_goal",
    "failure_reason",
    "sim_time_s",
    "wall_time_s",
)


class RunProgress:
    """``sim 120/240 s, goals 1/2, 14 commands accepted`` redrawn in place on a terminal's
    stderr; silent when stderr is not a terminal (logs, pipes, studies)."""

    def __init__(self, time_limit_s: float, goals_total: int) -> None:
        self.time_limit_s, self.goals_total = time_limit_s, goals_total
        self.shown = False

    def __call__(self, t: float, running: dict[str, float]) -> None:
        if not sys.stderr.isatty():
            return
        print(
            f"\rsim {t:.0f}/{self.time_limit_s:.0f} s, goals "
            f"{running['goals_completed']:.0f}/{self.goals_total}, "
            f"{running['commands_accepted']:.0f} commands accepted",
            end="",
            file=sys.stderr,
            flush=True,
        )
        self.shown = True

    def close(self) -> None:
        if self.shown:
            print(file=sys.stderr)


def _run(args: argparse.Namespace) -> int:
    import hashlib
    from pathlib import Path

    from simgesture.jsonio import dumps
    from simgesture.missions.episode import run_scenario
    from simgesture.missions.options import RunOptions
    from simgesture.missions.scenario import load_scenario
    from simgesture.recognition.threads import torch_threads

    scenario_file = _scenario_file(args.scenario)
    scenario = load_scenario(scenario_file)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    mission = scenario.mission
    progress = RunProgress(
        scenario.time_limit_s, len(mission.waypoints) + len(mission.photo_targets)
    )
    options = RunOptions(
        recognizer=args.recognizer,
        seed=args.seed,
        out=out,
        rule=args.rule,
        camera_fps=0.0 if args.no_camera else args.camera_fps,
        enrol=args.enrol,
        faults=args.faults,
    )
    digest = hashlib.sha256(scenario_file.read_bytes()).hexdigest()
    try:
        with _owned(args, "run", out, scenario_sha256=digest), torch_threads():
            score = run_scenario(scenario, options, progress)  # one thread, as in a study
    finally:
        progress.close()
    terms = score.to_dict()
    print(dumps({k: terms[k] for k in RUN_SUMMARY}))
    if args.enrol:
        kept = "adapted to the operator" if score.enrolment_adapted else "kept as it was"
        print(
            f"enrolment: {score.enrolment_s:.0f} s of the operator's time; the model {kept}",
            file=sys.stderr,
        )
    if not score.success:
        print(f"mission failed: {score.failure_reason}", file=sys.stderr)
    photos = score.photos_taken
    written = ["score.json", "recording.rrd", *([f"{photos} photos in photos/"] if photos else [])]
    print(f"written to {out}/ ({', '.join(written)})", file=sys.stderr)
    return 0


def _sensors(args: argparse.Namespace) -> int:
    from simgesture.recognition.checkpoint import Recognizer
    from simgesture.recognition.device_subsets import INFO_KEY, MIN_SUBSET_ACCURACY, subset_info
    from simgesture.recognition.experiment import dataset_windows, select_participants
    from simgesture.recognition.windows import Windows

    recognizer = Recognizer.load(args.checkpoint)
    dataset = _read_dataset(args.data)
    people = [p for p in args.participants.split(",") if p] if args.participants else None
    dataset = select_participants(dataset, people)
    windows = Windows.concatenate(
        list(dataset_windows(dataset, recognizer.stream_ids, recognizer.window).values())
    )
    who = ",".join(sorted({s.participant for s in dataset.sessions}))
    print(f"{'accuracy':>8s}  usable  devices ({len(windows)} windows of {who})")
    info = subset_info(
        recognizer,
        windows,
        list(dataset.manifest.classes),
        f"{args.data}: {who}",
        lambda subset, accuracy: print(
            f"{accuracy:8.3f}  {'yes' if accuracy >= MIN_SUBSET_ACCURACY else 'no':6s}  {subset}"
        ),
    )
    if args.write:
        recognizer.info = {**recognizer.info, INFO_KEY: info}
        recognizer.save(args.checkpoint)
        print(f"written into {args.checkpoint} (info[{INFO_KEY!r}])", file=sys.stderr)
    return 0


def _info(args: argparse.Namespace) -> int:
    from simgesture.recognition.model_card import describe

    print(describe(args.model))
    return 0


def _study_spec(args: argparse.Namespace, conditions: str | None):
    """The study the arguments describe; ``conditions`` None leaves them for the caller to
    fill in (the curve flies each of its own checkpoints)."""
    import glob

    from simgesture.missions.scenario_checks import check_time_limit
    from simgesture.study.plan import (
        StudySpec,
        parse_conditions,
        parse_fault_axis,
        scenario_files,
        with_faults,
    )

    paths = [
        p
        for pattern in args.scenarios
        for p in (sorted(glob.glob(pattern)) or [str(_scenario_file(pattern))])
    ]
    for option, value, least, most in (
        ("--seeds", args.seeds, 1, MAX_SEEDS),
        ("--workers", args.workers, 0, MAX_WORKERS),
        ("--camera-fps", args.camera_fps, 0, MAX_CAMERA_FPS),
    ):
        if not least <= value <= most:
            raise ValueError(f"{option} must be within {least}..{most}, got {value}")
    if args.time_limit is not None:
        try:
            check_time_limit(args.time_limit)
        except ValueError as error:
            raise ValueError(f"--time-limit: {str(error).partition(': ')[2]}") from None
    if conditions is not None and not conditions.strip():
        raise ValueError("--conditions: no condition given (e.g. --conditions model,oracle)")
    faults = parse_fault_axis(args.faults)
    return StudySpec(
        scenario_files(paths),
        with_faults(parse_conditions(conditions), faults) if conditions is not None else (),
        tuple(range(args.seed_offset, args.seed_offset + args.seeds)),
        args.record,
        args.camera_fps,
        args.time_limit,
        args.rule,
    )


def _study(args: argparse.Namespace) -> int:
    import os
    from pathlib import Path

    from simgesture.outputs import folder_lock
    from simgesture.study.runner import run_study

    spec = _study_spec(args, args.conditions)
    workers = args.workers or os.cpu_count() or 1
    out = Path(args.out)
    # a study resumes, and its study.json checks the settings that must not change
    with (
        folder_lock(out, "`simgesture study`"),
        _owned(args, "study", out, resumes=True, ignore=tuple(vars(args))),
    ):
        table = run_study(spec, out, workers, args.backend, args.ray_address)
    print(f"{len(table.rows)} runs in {out}/results.csv; report: {out}/report.md")
    return 0


def _read_dataset(
    path: str,
    max_gap_s: float | None = None,
    rate_tolerance: float | None = None,
    skip_bad_sessions: bool = False,
):
    """Read a dataset with a progress line; report repairs and skipped sessions on stderr."""
    from simgesture.streams.recorded import read_dataset

    def show(done: int, total: int, key: str) -> None:
        print(
            f"\rreading {path}: {done}/{total} sessions ({key})",
            end="",
            file=sys.stderr,
            flush=True,
        )

    try:
        dataset = read_dataset(
            path,
            max_gap_s,
            show,
            rate_tolerance=rate_tolerance,
            skip_bad_sessions=skip_bad_sessions,
        )
    finally:
        print(file=sys.stderr)
    for session in dataset.sessions:
        for repair in session.repairs:
            print(f"repaired: {repair}", file=sys.stderr)
    for reason in dataset.skipped:
        print(f"skipped: {reason}", file=sys.stderr)
    if dataset.skipped:
        total = len(dataset.skipped) + len(dataset.sessions)
        print(
            f"skipped {len(dataset.skipped)} of {total} sessions (--skip-bad-sessions)",
            file=sys.stderr,
        )
    return dataset


def _read_experiment_data(args: argparse.Namespace):
    """The dataset of ``train``, ``ablate`` or ``curve``, under their reading flags."""
    return _read_dataset(args.data, args.max_gap, args.rate_tolerance, args.skip_bad_sessions)


def _timing_limit(key: str) -> Callable[[str], float]:
    """An argparse type: a number the reader accepts as its timing limit ``key``."""

    def parse(text: str) -> float:
        from simgesture.streams.synchronise import limit_problem

        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        problem = limit_problem("the value", key, value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value

    return parse


def _experiment_spec(args: argparse.Namespace, modalities: str | None = None):
    import dataclasses

    from simgesture.recognition.config import named_config
    from simgesture.recognition.enrolment import MIN_TRIALS
    from simgesture.recognition.experiment import ExperimentSpec
    from simgesture.recognition.training import TrainSettings
    from simgesture.recognition.windows import WindowSettings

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
        window = WindowSettings(args.window, args.step, args.threshold)
    except ValueError as error:
        raise ValueError(f"--window, --step, --threshold: {error}") from None
    return ExperimentSpec(
        split=args.split,
        test=[p for p in args.test.split(",") if p] if args.test else None,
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
        folds=[f for f in args.folds.split(",") if f] if args.folds else None,
        participants=[p for p in args.participants.split(",") if p] if args.participants else None,
        validation_participants=args.validation_participants,
        enrol_trials=enrol,
        floor=getattr(args, "floor", "off"),
    )


def _train(args: argparse.Namespace) -> int:
    from simgesture.recognition.experiment import ProgressLine, run_experiment

    spec = _experiment_spec(args)  # every option checked before the data are read
    with _owned(args, "train", args.out):
        summary = run_experiment(_read_experiment_data(args), spec, args.out, ProgressLine)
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
    from simgesture.recognition.checkpoint import Recognizer
    from simgesture.recognition.enrolment import MIN_TRIALS
    from simgesture.recognition.enrolment_eval import evaluate_enrolment, write_enrolment

    if args.trials < MIN_TRIALS:
        raise ValueError(
            f"--trials: at least {MIN_TRIALS} (the guard cross-fits), got {args.trials}"
        )
    recognizer = Recognizer.load(args.checkpoint)
    with _owned(args, "enrol", args.out):
        dataset = _read_dataset(args.data)
        people = (
            [p for p in args.participants.split(",") if p]
            if args.participants
            else sorted({s.participant for s in dataset.sessions})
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
    import os
    from pathlib import Path

    from simgesture.recognition.experiment import ProgressLine
    from simgesture.study.population import population_curve

    counts = [int(c) for c in args.counts.split(",") if c.strip()]
    study = _study_spec(args, None) if args.scenarios else None
    spec = _experiment_spec(args)
    with _owned(args, "curve", args.out, ignore=("counts",), resumes=True):  # counts add up
        points = population_curve(
            _read_experiment_data(args),
            spec,
            counts,
            study,
            Path(args.out),
            args.workers or os.cpu_count() or 1,
            progress=ProgressLine,
        )
    for p in points:
        print(
            f"{p.participants:3d} participants: macro F1 {p.macro_f1:.3f}, missions "
            f"{p.successes}/{p.missions}"
        )
    print(f"curve written to {args.out}/curve.md, curve.csv, curve.png")
    return 0


FAULTS_HELP = (
    "sensor faults on top of the scenario's: none, drop:DEVICE@START[+DURATION], "
    "loss:FRACTION[/BURST], clock:DEVICE@START=STEP, drift:DEVICE=PPM, "
    "flat:GLOVE@START[+DURATION], slip:WATCH@START=DEGREES, noise:DEVICE@START+DURATION=SCALE; "
    "several joined by & (docs/faults.md)"
)


def _add_study_arguments(parser: argparse.ArgumentParser, required: bool = True) -> None:
    parser.add_argument(
        "--scenarios",
        nargs="+",
        required=required,
        help="scenario files or globs (scenarios/*.toml), or shipped names",
    )
    parser.add_argument("--seeds", type=int, default=10, help="seeds per scenario and condition")
    parser.add_argument(
        "--faults",
        default="none",
        help="an axis of its own: comma-separated fault sets, each condition flown under "
        "each (" + FAULTS_HELP + ")",
    )
    parser.add_argument(
        "--seed-offset",
        type=int,
        default=0,
        help="first seed (each scenario and condition flies seeds offset .. offset + seeds - 1)",
    )
    parser.add_argument(
        "--workers", type=int, default=0, help="worker processes (default: 0, every core)"
    )
    parser.add_argument(
        "--record",
        choices=["failures", "all", "none"],
        default="failures",
        help="which runs keep a Rerun recording",
    )
    parser.add_argument(
        "--camera-fps", type=float, default=0.0, help="onboard camera frames in kept recordings"
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="override every scenario's time limit, s (default: each scenario's own)",
    )
    _add_rule_argument(parser)


def _add_force_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into --out even when it holds another command's output or this "
        "command's under other settings: clears it first",
    )


def _add_rule_argument(parser: argparse.ArgumentParser) -> None:
    from simgesture.recognition.decision import RULES

    parser.add_argument(
        "--rule",
        choices=RULES,
        default=None,
        help="decision rule: agreement (k of n windows) or evidence (summed "
        "over hops with a leak); default: the scenario's",
    )


def _ablate(args: argparse.Namespace) -> int:
    from simgesture.recognition.ablation import parse_combinations, run_ablation
    from simgesture.recognition.config import BaselineConfig
    from simgesture.recognition.experiment import ProgressLine

    combinations = parse_combinations(args.combinations)
    # rows of other combinations add up in one folder, each read back when it is there
    spec = _experiment_spec(args, modalities="")
    with _owned(args, "ablate", args.out, ignore=("combinations", "no_baseline"), resumes=True):
        rows = run_ablation(
            _read_experiment_data(args),
            spec,
            args.out,
            progress=ProgressLine,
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


def _add_experiment_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    parser.add_argument(
        "--max-gap",
        type=_timing_limit("max_gap_s"),
        default=None,
        metavar="S",
        help="longest interval between a device's samples that is filled, s "
        "(default: the manifest's max_gap_s, else 0.25)",
    )
    parser.add_argument(
        "--rate-tolerance",
        type=_timing_limit("rate_tolerance"),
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
        default=None,
        help="explicit split: comma-separated test participants (P02,P04); "
        "default: the --split folds",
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
    parser.add_argument("--window", type=float, default=3.0, help="window length, s")
    parser.add_argument("--step", type=float, default=1.0, help="window step, s")
    parser.add_argument(
        "--threshold", type=float, default=0.75, help="fraction of a window a class must cover"
    )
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
        "--folds", default=None, help="run only these folds (comma-separated names; default: all)"
    )
    parser.add_argument(
        "--validation-participants",
        type=int,
        default=1,
        help="with --test: validate (early stopping, operating points) on "
        "this many of the other participants, the first in sorted order",
    )
    parser.add_argument(
        "--participants",
        default=None,
        help="use only these participants (comma-separated ids; default: all)",
    )
    parser.add_argument("--out", required=True, help="output folder")


class _HelpWithDefaults(argparse.HelpFormatter):
    """Option help that ends with the option's default, unless the help already names it (or
    there is none to show: a flag, a None the help explains, a required option)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        help_text = action.help or ""
        if (
            "default" in help_text
            or action.default is None
            or action.default is False
            or action.default is argparse.SUPPRESS
            or action.required
            or not action.option_strings
        ):
            return help_text
        return f"{help_text} (default: %(default)s)"


def _check_numbers(args: argparse.Namespace) -> None:
    """Seeds and frame rates must be finite and at least 0, whichever command takes them, and
    a frame rate at most ``MAX_CAMERA_FPS``."""
    for name in ("seed", "seed_offset", "camera_fps"):
        value = getattr(args, name, None)
        flag = "--" + name.replace("_", "-")
        if value is not None and not (value >= 0 and math.isfinite(value)):
            raise ValueError(f"{flag} must be a finite number at least 0, got {value}")
        if name == "camera_fps" and value is not None and value > MAX_CAMERA_FPS:
            raise ValueError(f"{flag} must be at most {MAX_CAMERA_FPS:g}, got {value}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="simgesture",
        description="Drive a MuJoCo quadrotor and rover by wearable-sensed arm gestures.",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    run = commands.add_parser(
        "run",
        help="fly or drive a mission headless, scored and recorded",
        formatter_class=_HelpWithDefaults,
    )
    run.add_argument("scenario", help="a scenario .toml, or the name of a shipped one")
    run.add_argument(
        "--recognizer",
        default=None,
        help="model[:CKPT] | oracle | confusion:FILE | accuracy:P (default: the scenario's)",
    )
    run.add_argument(
        "--seed",
        type=int,
        default=None,
        help="the run's seed (operator, session, recogniser draws); default: the scenario's",
    )
    _add_rule_argument(run)
    run.add_argument("--out", default=None, help="output folder (default: runs/<scenario>)")
    camera = run.add_mutually_exclusive_group()
    camera.add_argument(
        "--camera-fps",
        type=float,
        default=2.0,
        help="onboard camera frames per second in the recording",
    )
    camera.add_argument(
        "--no-camera", action="store_true", help="no onboard camera frames in the recording"
    )
    run.add_argument(
        "--enrol",
        action="store_true",
        help="the operator first performs the enrolment protocol (each gesture of the "
        "vehicle's vocabulary twice, 3 to 4 min for the quadrotor) and the model adapts",
    )
    run.add_argument("--faults", default="none", help=FAULTS_HELP)
    _add_force_argument(run)
    run.set_defaults(handler=_run)

    study = commands.add_parser(
        "study",
        help="sweep scenarios x recognisers x seeds; results.csv and report.md",
        formatter_class=_HelpWithDefaults,
    )
    _add_study_arguments(study)
    study.add_argument(
        "--conditions",
        required=True,
        help="comma-separated: oracle, model[:CKPT], accuracy:P, "
        "confusion:FILE, swap:A>B[@P], each optionally +agreement or "
        "+evidence (the decision rule it flies under, e.g. "
        "model,model+evidence); a model +enrol (before the rule) enrols each "
        "operator first (model+enrol, model+enrol+evidence); 'dangerous' adds a "
        "swap probe of every dangerous pair",
    )
    study.add_argument("--out", required=True, help="study folder (resumed when it exists)")
    study.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="local: a process pool on this machine; ray: a Ray cluster",
    )
    study.add_argument(
        "--ray-address", default=None, help="an existing Ray cluster (default: start a local one)"
    )
    _add_force_argument(study)
    study.set_defaults(handler=_study)

    synth = commands.add_parser(
        "synth", help="write a synthetic dataset in the recorded format (claps sync)"
    )
    synth.add_argument("--out", required=True, help="dataset folder to write")
    synth.add_argument("--participants", type=int, default=6)
    synth.add_argument("--sessions", type=int, default=5)
    synth.add_argument("--seed", type=int, default=0)
    _add_force_argument(synth)
    synth.set_defaults(handler=_synth)

    from simgesture.datasets import DATASETS

    imported = commands.add_parser(
        "import-dataset",
        help="convert a public wearable dataset into the recorded format",
        description="Datasets: " + "; ".join(f"{k}: {v[1]}" for k, v in DATASETS.items()),
    )
    imported.add_argument("name", choices=sorted(DATASETS))
    imported.add_argument("--out", required=True, help="dataset folder to write")
    _add_force_argument(imported)
    imported.set_defaults(handler=_import_dataset)

    train = commands.add_parser(
        "train",
        help="cross-validated training of the fused recogniser on a dataset",
        formatter_class=_HelpWithDefaults,
    )
    _add_experiment_arguments(train)
    train.add_argument(
        "--modalities",
        default=None,
        help="stream ids (watch_left.acc) or sensor kinds (acc), "
        "comma-separated (default: every stream of the dataset)",
    )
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
    _add_force_argument(train)
    train.set_defaults(handler=_train)

    enrol = commands.add_parser(
        "enrol",
        help="per person of a dataset, a checkpoint's macro F1 with and without enrolment",
        formatter_class=_HelpWithDefaults,
    )
    enrol.add_argument("checkpoint")
    enrol.add_argument("data", help="dataset folder (dataset.toml + sessions)")
    enrol.add_argument("--out", required=True, help="folder for enrolment.csv, .json and .png")
    enrol.add_argument(
        "--participants", default=None, help="comma-separated (default: every participant)"
    )
    enrol.add_argument(
        "--trials", type=int, default=2, help="trials of each class that adapt (at least 2)"
    )
    _add_force_argument(enrol)
    enrol.set_defaults(handler=_enrol)

    sensors = commands.add_parser(
        "sensors",
        help="how well a checkpoint decides from each subset of its devices; which suffice "
        "for a mission to go on deciding when the others are lost",
        formatter_class=_HelpWithDefaults,
    )
    sensors.add_argument("checkpoint")
    sensors.add_argument("data", help="dataset folder of people the checkpoint did not train on")
    sensors.add_argument(
        "--participants", default=None, help="comma-separated (default: every participant)"
    )
    sensors.add_argument(
        "--write",
        action="store_true",
        help="keep the figures in the checkpoint (missions use them)",
    )
    sensors.set_defaults(handler=_sensors)

    ablate = commands.add_parser(
        "ablate",
        help="the study's modality ablation: one run per sensor combination",
        formatter_class=_HelpWithDefaults,
    )
    _add_experiment_arguments(ablate)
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
    _add_force_argument(ablate)
    ablate.set_defaults(handler=_ablate)

    curve = commands.add_parser(
        "curve",
        help="held-out macro F1 and mission success against training participants",
        formatter_class=_HelpWithDefaults,
    )
    _add_experiment_arguments(curve)
    curve.add_argument(
        "--modalities",
        default=None,
        help="stream ids (watch_left.acc) or sensor kinds (acc), "
        "comma-separated (default: every stream of the dataset)",
    )
    curve.add_argument(
        "--counts",
        default="6,12,24,40",
        help="training participant counts, comma-separated (each must leave "
        "the test and validation participants out)",
    )
    _add_study_arguments(curve, required=False)
    _add_force_argument(curve)
    curve.set_defaults(handler=_curve)

    info = commands.add_parser(
        "info",
        help="what a checkpoint or ONNX graph is, how and from what it was trained",
    )
    info.add_argument("model", help="a recogniser checkpoint (.pt) or exported graph (.onnx)")
    info.set_defaults(handler=_info)

    commands.add_parser(  # parsed by simgesture.recognition.explain (see _PASS_THROUGH)
        "explain", help="per-class LLR contributions and attention maps of a checkpoint"
    )
    commands.add_parser(  # parsed by simgesture.recognition.tradeoff (see _PASS_THROUGH)
        "operating-points",
        help="choose a checkpoint's per-class operating points for the loop; trade-off PNG",
    )
    commands.add_parser(  # parsed by simgesture.recognition.results_table (see _PASS_THROUGH)
        "results-table", help="cross-validated runs side by side, as a Markdown table"
    )
    commands.add_parser(  # parsed by simgesture.recognition.export (see _PASS_THROUGH)
        "export", help="write a checkpoint as one ONNX graph and a JSON sidecar"
    )
    commands.add_parser(  # parsed by simgesture.viz.view (see _PASS_THROUGH)
        "view", help="open a recording (.rrd) in the Rerun viewer"
    )

    bench = commands.add_parser("bench", help="run a benchmark and print its figures")
    bench.add_argument(
        "target", choices=["envs", "synth", "recognizer", "mission", "study", "enrolment"]
    )
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options of that benchmark")
    bench.set_defaults(handler=_bench)
    return parser


# Commands that parse their own arguments (so that their --help is their own).
_PASS_THROUGH = {
    "explain": "simgesture.recognition.explain",
    "operating-points": "simgesture.recognition.tradeoff",
    "export": "simgesture.recognition.export",
    "results-table": "simgesture.recognition.results_table",
    "view": "simgesture.viz.view",
}


def main(argv: Sequence[str] | None = None) -> int:
    from simgesture.provenance import record_command

    argv = list(sys.argv[1:] if argv is None else argv)
    record_command(argv)
    if argv and argv[0] in _PASS_THROUGH:
        import importlib

        command = argv[0]
        module = importlib.import_module(_PASS_THROUGH[command])

        def run() -> int:
            return module.main(argv[1:])

    else:
        args = build_parser().parse_args(argv)
        command = args.command

        def run() -> int:
            _check_numbers(args)
            return args.handler(args)

    try:
        return run()
    # bad input (scenarios, checkpoints, datasets, options, results files), outputs that
    # cannot be written, a missing optional extra, a study worker that died; anything else
    # is a bug and shows its traceback
    except (ValueError, OSError, ImportError) as error:
        print(f"simgesture {command}: error: {error}", file=sys.stderr)
        return 2
    except StudyInterrupted as stop:  # SIGINT or SIGTERM: workers ended, finished rows kept
        print(f"simgesture {command}: {stop}", file=sys.stderr)
        return stop.exit_status
    except KeyboardInterrupt:  # Ctrl-C: an output folder it owned is marked partial
        print(
            f"simgesture {command}: interrupted; the output it was writing is marked partial "
            "(simgesture-output.json), or the output it was replacing is back as it was",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
