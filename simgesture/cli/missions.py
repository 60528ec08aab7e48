"""``simgesture run`` (one mission) and ``simgesture study`` (a sweep of missions)."""

from __future__ import annotations

import argparse
import sys

from simgesture.cli.common import (
    EXIT_MISSION_FAILED,
    FAULTS_HELP,
    MAX_CAMERA_FPS,
    MAX_SEEDS,
    MAX_WORKERS,
    HelpWithDefaults,
    add_force_argument,
    add_inference_argument,
    add_renamed,
    add_rule_argument,
    check_time_limit_option,
    owned,
    scenario_file,
    worker_count,
)
from simgesture.cli.progress import StatusLine
from simgesture.missions.options import RunOptions
from simgesture.missions.recognizers import KINDS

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
    """``sim 120/240 s, goals 1/2, 14 commands accepted`` on stderr: redrawn in place on a
    terminal, a plain line every few seconds in a log; then what the run does after the
    mission (``phase``)."""

    def __init__(self, time_limit_s: float, goals_total: int) -> None:
        self.time_limit_s, self.goals_total = time_limit_s, goals_total
        self.status = StatusLine()

    def __call__(self, t: float, running: dict[str, float]) -> None:
        self.status.show(
            f"sim {t:.0f}/{self.time_limit_s:.0f} s, goals "
            f"{running['goals_completed']:.0f}/{self.goals_total}, "
            f"{running['commands_accepted']:.0f} commands accepted"
        )

    def phase(self, what: str) -> None:
        self.status.close()
        print(f"{what} ...", file=self.status.stream, flush=True)

    def close(self) -> None:
        self.status.close()


def _run(args: argparse.Namespace) -> int:
    import hashlib
    from pathlib import Path

    from simgesture.jsonio import dumps
    from simgesture.missions.episode import run_scenario
    from simgesture.missions.scenario import load_scenario
    from simgesture.recognition.deploy.threads import torch_threads

    path = scenario_file(args.scenario)
    scenario = load_scenario(path)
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
        record=args.record,
        enrol=args.enrol,
        faults=args.faults,
        inference=args.inference,
    )
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    try:
        with owned(args, "run", out, scenario_sha256=digest), torch_threads():
            # one thread, as in a study
            score = run_scenario(scenario, options, progress, progress.phase)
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
    photos = score.photos_taken
    written = [
        "events.jsonl",
        "score.json",
        *(["recording.rrd"] if args.record else []),
        *([f"{photos} photos in photos/"] if photos else []),
    ]
    print(f"written to {out}/ ({', '.join(written)})", file=sys.stderr)
    if not score.success:
        print(f"mission failed: {score.failure_reason}", file=sys.stderr)
        return EXIT_MISSION_FAILED
    return 0


def study_spec(args: argparse.Namespace, conditions: str | None):
    """The study the arguments describe; ``conditions`` None leaves them for the caller to
    fill in (the curve flies each of its own checkpoints)."""
    import glob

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
        for p in (sorted(glob.glob(pattern)) or [str(scenario_file(pattern))])
    ]
    for option, value, least, most in (
        ("--operators", args.operators, 1, MAX_SEEDS),
        ("--workers", worker_count(args.workers), 1, MAX_WORKERS),
        ("--camera-fps", args.camera_fps, 0, MAX_CAMERA_FPS),
    ):
        if not least <= value <= most:
            raise ValueError(f"{option} must be within {least}..{most}, got {value}")
    check_time_limit_option(args.time_limit)
    if conditions is not None and not conditions.strip():
        raise ValueError("--conditions: no condition given (e.g. --conditions model,oracle)")
    faults = parse_fault_axis(args.faults)
    return StudySpec(
        scenario_files(paths),
        with_faults(parse_conditions(conditions), faults) if conditions is not None else (),
        tuple(range(args.seed_offset, args.seed_offset + args.operators)),
        args.record,
        args.camera_fps,
        args.time_limit,
        args.rule,
        args.inference,
    )


def _study(args: argparse.Namespace) -> int:
    from pathlib import Path

    from simgesture.outputs import folder_lock
    from simgesture.study.runner import run_study

    spec = study_spec(args, args.conditions)
    workers = worker_count(args.workers)
    out = Path(args.out)
    # a study resumes, and its study.json checks the settings that must not change
    with (
        folder_lock(out, "`simgesture study`"),
        owned(args, "study", out, resumes=True, ignore=tuple(vars(args))),
    ):
        table = run_study(spec, out, workers, args.backend, args.ray_address, rescore=args.rescore)
    print(f"{len(table.rows)} runs in {out}/results.csv; report: {out}/report.md")
    return 0


def _workers(text: str) -> int | None:
    """``--workers N``: N processes; the old ``0`` (every core) still means that, with a
    warning."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value == 0:
        print(
            "simgesture: warning: --workers 0 is deprecated; leave --workers out for one "
            "process per core",
            file=sys.stderr,
        )
        return None
    return value


def add_study_arguments(parser: argparse.ArgumentParser, required: bool = True) -> None:
    parser.add_argument(
        "--scenarios",
        nargs="+",
        required=required,
        help="scenario files or globs (scenarios/*.toml), or shipped names",
    )
    parser.add_argument(
        "--operators",
        type=int,
        default=10,
        metavar="N",
        help="operators (seeds) per scenario and condition",
    )
    add_renamed(parser, "--seeds", "--operators", int)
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
        help="first operator's seed (each scenario and condition flies the operators "
        "offset .. offset + N - 1)",
    )
    parser.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="worker processes (default: one per core of this machine)",
    )
    parser.add_argument(
        "--record",
        choices=["failures", "all", "none"],
        default="failures",
        help="which runs keep a Rerun recording",
    )
    parser.add_argument(
        "--camera-fps",
        type=float,
        default=RunOptions.camera_fps,
        help="onboard camera frames per second in kept recordings (0: none)",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="override every scenario's time limit, s (default: each scenario's own)",
    )
    add_rule_argument(parser)
    add_inference_argument(parser)


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's subcommands to ``commands``."""
    run = commands.add_parser(
        "run",
        help="fly or drive a mission headless, scored and recorded",
        formatter_class=HelpWithDefaults,
    )
    run.add_argument("scenario", help="a scenario .toml, or the name of a shipped one")
    run.add_argument(
        "--recognizer",
        default=None,
        help=f"the recogniser: {KINDS} (default: the scenario's)",
    )
    run.add_argument(
        "--seed",
        type=int,
        default=None,
        help="the run's seed (operator, session, recogniser draws); default: the scenario's",
    )
    add_rule_argument(run)
    add_inference_argument(run)
    run.add_argument("--out", default=None, help="output folder (default: runs/<scenario>)")
    camera = run.add_mutually_exclusive_group()
    camera.add_argument(
        "--camera-fps",
        type=float,
        default=RunOptions.camera_fps,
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
    run.add_argument(
        "--record",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write the Rerun recording (recording.rrd); --no-record for the score alone",
    )
    add_force_argument(run)
    run.set_defaults(handler=_run)

    study = commands.add_parser(
        "study",
        help="sweep scenarios x recognisers x seeds; results.csv and report.md",
        formatter_class=HelpWithDefaults,
    )
    add_study_arguments(study)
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
    study.add_argument(
        "--rescore",
        action="store_true",
        help="resuming a study that other code flew: first score its runs again from their "
        "stored logs by this code, then fly the rest with it",
    )
    add_force_argument(study)
    study.set_defaults(handler=_study)
