"""``simgesture``: the parser, assembled from the command modules, and the one error
convention every command follows (exit statuses in ``simgesture.cli.common``)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from simgesture.cli import (
    bench,
    datasets,
    explain,
    export,
    live,
    missions,
    models,
    operating_points,
    results_table,
    stored_runs,
    training,
    view,
)
from simgesture.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    Parser,
    check_numbers,
)
from simgesture.study.interrupt import StudyInterrupted

# Each module adds its subcommands, in the order `simgesture --help` lists them.
COMMAND_MODULES = (
    missions,
    stored_runs,
    live,
    datasets,
    training,
    models,
    explain,
    operating_points,
    results_table,
    export,
    view,
    bench,
)


def build_parser() -> Parser:
    parser = Parser(
        prog="simgesture",
        description="Drive a MuJoCo quadrotor and rover by wearable-sensed arm gestures.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(commands)
    parser.subcommands = commands.choices
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from simgesture.provenance import record_command

    argv = list(sys.argv[1:] if argv is None else argv)
    record_command(argv)
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    command = args.command
    if extra:  # named by the command's parser, so that the error names the command
        parser.subcommand(command).error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        check_numbers(args)
        return args.handler(args)
    # bad input (scenarios, checkpoints, datasets, options, results files), outputs that
    # cannot be written, a missing optional extra, a study worker that died; anything else
    # is a bug and shows its traceback
    except (ValueError, OSError, ImportError) as error:
        print(f"simgesture {command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except StudyInterrupted as stop:  # SIGINT or SIGTERM: workers ended, finished rows kept
        print(f"simgesture {command}: {stop}", file=sys.stderr)
        return stop.exit_status
    except KeyboardInterrupt:  # Ctrl-C: an output folder it owned is marked partial
        print(
            f"simgesture {command}: interrupted; the output it was writing is marked partial "
            "(simgesture-output.json), or the output it was replacing is back as it was",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
