"""``simgesture view FILE.rrd``: open a mission recording in the Rerun viewer.

Runs the ``rerun`` executable that ships with rerun-sdk (the viewer's version matches the SDK
that wrote the file). ``--web`` serves the web viewer instead (works on a headless machine;
open the printed address in a browser); it listens on 127.0.0.1 only unless ``--bind HOST``
says otherwise (rerun's own default, 0.0.0.0, would serve the recording to the whole network).
``--dry-run`` prints the command without running it.

Exit status: 0 (or the viewer's own), 1 when no display is available for the native viewer,
2 for a missing file or a file that is not a Rerun recording.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

DEFAULT_BIND = "127.0.0.1"
"""Where ``--web`` listens unless told otherwise: this machine only."""

RRD_MAGIC_PREFIX = b"RRF"
"""An .rrd file starts with ``RRF`` and a format digit (``RRF2`` in rerun 0.41)."""


def find_rerun_executable() -> Path | None:
    """The ``rerun`` binary of the installed rerun-sdk, or ``None`` if there is none."""
    name = "rerun.exe" if sys.platform.startswith("win") else "rerun"
    spec = importlib.util.find_spec("rerun_cli")  # ships the binary; importing it is not needed
    if spec is not None and spec.submodule_search_locations:
        for folder in spec.submodule_search_locations:
            candidate = Path(folder) / name
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return candidate
    beside = Path(sys.executable).parent / name  # the console script of the same environment
    if beside.is_file():
        return beside
    found = shutil.which("rerun")
    return Path(found) if found else None


def check_recording(path: Path) -> str | None:
    """Why ``path`` cannot be opened as a Rerun recording, or ``None`` if it can."""
    if not path.exists():
        return f"{path}: no such file"
    if not path.is_file():
        return f"{path}: not a file"
    try:
        with path.open("rb") as f:
            head = f.read(4)
    except OSError as e:
        return f"{path}: cannot be read ({e.strerror})"
    if len(head) < 4 or not head.startswith(RRD_MAGIC_PREFIX) or not head[3:4].isdigit():
        return f"{path}: not a Rerun recording (.rrd files start with 'RRF' and a version)"
    return None


def has_display(env: Mapping[str, str] | None = None, platform: str | None = None) -> bool:
    """Whether a native window can open: always on macOS/Windows, on Linux with X or Wayland."""
    env = os.environ if env is None else env
    platform = sys.platform if platform is None else platform
    if not platform.startswith("linux"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def viewer_command(
    executable: Path, recording: Path, *, web: bool = False, bind: str = DEFAULT_BIND
) -> list[str]:
    """The command that opens ``recording`` (natively, or in the web viewer on ``bind``)."""
    served = ["--web-viewer", "--bind", bind] if web else []
    return [str(executable), *served, str(recording)]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="simgesture view", description="Open a mission recording in the Rerun viewer."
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
    args = parser.parse_args(argv)

    problem = check_recording(args.recording)
    if problem is not None:
        print(f"simgesture view: {problem}", file=sys.stderr)
        return 2
    executable = find_rerun_executable()
    if executable is None:
        print(
            "simgesture view: the 'rerun' executable of rerun-sdk was not found; "
            "install rerun-sdk in this environment",
            file=sys.stderr,
        )
        return 2
    if not args.bind.strip():
        print("simgesture view: --bind needs an address (e.g. 127.0.0.1)", file=sys.stderr)
        return 2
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
        return 1
    try:
        return subprocess.call(command)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
