"""``rerun rrd optimize`` as a post-process: a finished recording compacted in place."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from simgesture.viz.view import find_rerun_executable


def optimize_recording(path: Path, *, timeout_s: float = 600.0) -> bool:
    """Compact ``path`` in place with ``rerun rrd optimize`` (fewer, larger chunks).

    The optimised copy replaces the file only when the command succeeds; otherwise the file is
    left as written and one warning line is printed. Returns whether it was replaced.
    """
    executable = find_rerun_executable()
    if executable is None:
        print(f"warning: {path} left unoptimised: no 'rerun' executable found", file=sys.stderr)
        return False
    tmp = path.with_name(path.name + ".optimized.tmp")
    try:
        done = subprocess.run(
            [str(executable), "rrd", "optimize", str(path), "-o", str(tmp)],
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
        if done.returncode != 0 or not tmp.is_file() or tmp.stat().st_size == 0:
            last = (done.stderr.strip().splitlines() or ["no output"])[-1]
            print(
                f"warning: {path} left unoptimised: rerun rrd optimize failed ({last})",
                file=sys.stderr,
            )
            return False
        os.replace(tmp, path)
        return True
    except (OSError, subprocess.SubprocessError) as e:
        print(f"warning: {path} left unoptimised: {e}", file=sys.stderr)
        return False
    finally:
        tmp.unlink(missing_ok=True)
