"""Opening a mission recording in the Rerun viewer (``simgesture view FILE.rrd``).

Runs the ``rerun`` executable that ships with rerun-sdk (the viewer's version matches the SDK
that wrote the file). ``--web`` serves the web viewer instead (works on a headless machine;
open the printed address in a browser); it listens on 127.0.0.1 only unless ``--bind HOST``
says otherwise (rerun's own default, 0.0.0.0, would serve the recording to the whole network).
``--dry-run`` prints the command without running it.

Exit status: 0 (or the viewer's own), 1 when no display is available for the native viewer,
2 for a missing file or a file that is not a Rerun recording.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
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


def verify_recording(executable: Path, path: Path, timeout_s: float = 120.0) -> str | None:
    """Why ``path``'s content is not a whole recording (``rerun rrd verify``: a file cut
    short by a crash or a full disk, a damaged one), or ``None`` when it is."""
    try:
        done = subprocess.run(
            [str(executable), "rrd", "verify", str(path)],
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
    except (OSError, subprocess.SubprocessError) as e:
        return f"{path}: could not be checked ({e})"
    if done.returncode == 0:
        return None
    last = (done.stderr.strip() or done.stdout.strip() or "no output").splitlines()[-1]
    return (
        f"{path}: a truncated or damaged recording (rerun rrd verify: {last}); record the run again"
    )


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


VULKAN_HINT = (
    "the viewer needs a Vulkan driver to render; on a machine without a GPU install Mesa's "
    "software one (Debian/Ubuntu: apt-get install mesa-vulkan-drivers)"
)

DEFAULT_WINDOW_SIZE = "1600x900"
"""The viewer's size, in logical points, for ``--screenshot`` (the PNG is at the screen scale)."""


class ScreenshotError(RuntimeError):
    """The headless viewer could not take the screenshot (the message says why)."""


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _viewer_failure(log: str) -> str:
    tail = " | ".join(line.strip() for line in log.strip().splitlines()[-3:])
    lowered = log.lower()
    if "adapter" in lowered or "vulkan" in lowered or "wgpu" in lowered:
        return f"the viewer could not start ({tail}); {VULKAN_HINT}"
    return f"the viewer stopped before the screenshot ({tail or 'no output'})"


def take_screenshot(
    executable: Path,
    recording: Path,
    out: Path,
    *,
    time_s: float | None = None,
    window_size: str = DEFAULT_WINDOW_SIZE,
    timeout_s: float = 120.0,
) -> float:
    """Save a PNG of ``recording`` in its layout at sim time ``time_s`` (default: its end).

    Starts the viewer headless (no window; it renders offscreen, with Mesa's lavapipe on a
    machine without a GPU) on a free port of 127.0.0.1, opens the file, waits for it to load,
    moves the time cursor with rerun's (experimental) viewer-control API, pauses and saves the
    screenshot. Returns the sim time shown, in seconds. Raises :class:`ScreenshotError`.
    """
    from rerun.experimental import ViewerClient

    from simgesture.viz.blueprint import TIMELINE

    port = _free_port()
    command = [
        str(executable),
        "--headless",
        "--hide-welcome-screen",
        "--window-size",
        window_size,
        "--bind",
        "127.0.0.1",
        "--port",
        str(port),
    ]
    deadline = time.monotonic() + timeout_s
    with tempfile.TemporaryFile(mode="w+") as log:
        proc = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)

        def read_log() -> str:
            log.flush()
            log.seek(0)
            return log.read()

        try:
            while True:  # wait for the viewer's server to answer (connect is eager)
                if proc.poll() is not None:
                    raise ScreenshotError(_viewer_failure(read_log()))
                try:
                    client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
                    client.get_state()
                    break
                except Exception:  # not listening yet
                    if time.monotonic() > deadline:
                        raise ScreenshotError("the viewer did not start in time") from None
                    time.sleep(0.2)
            while True:  # the control service may refuse the first calls while starting
                try:
                    client.open(str(recording.resolve()))
                    break
                except Exception:
                    if proc.poll() is not None or time.monotonic() > deadline:
                        raise
                    time.sleep(0.5)
            shown: float | None = None
            while True:  # until everything has arrived and the timeline is known
                if proc.poll() is not None:
                    raise ScreenshotError(_viewer_failure(read_log()))
                state = client.get_state()
                timeline = next(
                    (
                        t
                        for r in state.recordings
                        if r.store_id == state.active_recording
                        for t in r.timelines
                        if t.name == TIMELINE and t.end is not None
                    ),
                    None,
                )
                if not state.loading and timeline is not None:
                    break
                if time.monotonic() > deadline:
                    raise ScreenshotError(f"{recording}: did not load in time")
                time.sleep(0.2)
            end_s = timeline.end / 1e9
            shown = end_s if time_s is None else min(max(time_s, timeline.start / 1e9), end_s)
            client.set_time(TIMELINE, duration=shown, play_state="paused")
            time.sleep(1.0)  # let the chunks at the cursor arrive and a frame be painted
            client.save_screenshot(str(out.resolve()))
            time.sleep(1.0)
            client.save_screenshot(str(out.resolve()))  # again: chunks fetched on demand
        except ScreenshotError:
            raise
        except Exception as e:  # the control API failed
            if proc.poll() is not None:
                raise ScreenshotError(_viewer_failure(read_log())) from e
            raise ScreenshotError(f"the viewer failed: {e}") from e
        finally:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
    if not out.is_file():
        raise ScreenshotError(f"the viewer did not write {out}")
    return shown
