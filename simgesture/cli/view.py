"""``simgesture view FILE.rrd``: open a mission recording in the Rerun viewer
(``simgesture.viz.view``), serve it to a browser, or save a picture of its layout.

Exit status: 0 (or the viewer's own); 2 for a missing file, a file that is not a Rerun
recording or a bad option; 4 when the viewer cannot be shown (no display for the native
viewer, a screenshot that failed).
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

from simgesture.cli.common import EXIT_CHECK_FAILED, EXIT_INTERRUPTED
from simgesture.viz.view import (
    DEFAULT_BIND,
    DEFAULT_WINDOW_SIZE,
    ScreenshotError,
    check_recording,
    find_rerun_executable,
    has_display,
    take_screenshot,
    verify_recording,
    viewer_command,
)


def register(commands: argparse._SubParsersAction) -> None:
    """Add ``simgesture view``."""
    parser = commands.add_parser(
        "view",
        help="open a recording (.rrd) in the Rerun viewer",
        description="Open a mission recording in the Rerun viewer.",
    )
    parser.add_argument("recording", type=Path, help="a .rrd file written by a mission")
    parser.add_argument(
        "--web", action="store_true", help="serve the web viewer (for a machine without a display)"
    )
    parser.add_argument(
        "--bind",
        metavar="HOST",
        default=DEFAULT_BIND,
        help="the address --web listens on (default: %(default)s, this machine "
        "only; 0.0.0.0 or :: for every interface)",
    )
    parser.add_argument(
        "--dry-run", action="store_true", help="print the viewer command instead of running it"
    )
    parser.add_argument(
        "--screenshot",
        metavar="OUT.png",
        type=Path,
        help="save a picture of the layout (headless viewer, no display needed) and exit",
    )
    parser.add_argument(
        "--time",
        metavar="T",
        type=float,
        help="with --screenshot: the sim time to show, in seconds (default: the end)",
    )
    parser.add_argument(
        "--window-size",
        metavar="WxH",
        default=DEFAULT_WINDOW_SIZE,
        help="with --screenshot: the viewer's size (default: %(default)s)",
    )
    parser.set_defaults(handler=_view)


def _view(args: argparse.Namespace) -> int:
    if args.time is not None and args.screenshot is None:
        raise ValueError("--time needs --screenshot")
    if args.screenshot is not None and args.web:
        raise ValueError("--screenshot and --web exclude each other")
    if not args.bind.strip():
        raise ValueError("--bind needs an address (e.g. 127.0.0.1)")
    problem = check_recording(args.recording)
    if problem is not None:
        raise ValueError(problem)
    executable = find_rerun_executable()
    if executable is None:
        raise ImportError(
            "the 'rerun' executable of rerun-sdk was not found; install rerun-sdk in this "
            "environment"
        )
    problem = verify_recording(executable, args.recording)
    if problem is not None:
        raise ValueError(problem)
    if args.screenshot is not None:
        try:
            shown = take_screenshot(
                executable,
                args.recording,
                args.screenshot,
                time_s=args.time,
                window_size=args.window_size,
            )
        except ScreenshotError as e:
            print(f"simgesture view: screenshot failed: {e}", file=sys.stderr)
            return EXIT_CHECK_FAILED
        print(f"{args.screenshot}: the layout at sim time {shown:.2f} s")
        return 0
    command = viewer_command(executable, args.recording, web=args.web, bind=args.bind.strip())
    if args.dry_run:
        print(shlex.join(command))
        return 0
    if not args.web and not has_display():
        print(
            "simgesture view: no display available (neither DISPLAY nor WAYLAND_DISPLAY is "
            "set). Use --web to serve the web viewer and open it in a browser, or copy the "
            "file to a machine with a display.",
            file=sys.stderr,
        )
        return EXIT_CHECK_FAILED
    try:
        return subprocess.call(command)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
