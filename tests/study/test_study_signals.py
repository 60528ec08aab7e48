"""A study stopped by SIGINT or SIGTERM ends its workers, keeps its finished rows, and the
same command resumes it to every row exactly once."""

import contextlib
import csv
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from simgesture.study import executors
from simgesture.study.interrupt import StudyInterrupted
from simgesture.study.plan import StudySpec, parse_conditions, scenario_files
from simgesture.study.runner import run_study

HERE = Path(__file__).parent
SCENARIOS = [HERE / "short_quadrotor.toml", HERE / "short_rover.toml"]
SEEDS = 3
pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def study_command(out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "simgesture.cli",
        "study",
        "--scenarios",
        *map(str, SCENARIOS),
        "--conditions",
        "oracle",
        "--operators",
        str(SEEDS),
        "--workers",
        "2",
        "--record",
        "all",
        "--time-limit",
        "4",
        "--out",
        str(out),
    ]


def environment() -> dict[str, str]:
    """This checkout first on the study's import path."""
    paths = [str(HERE.parents[1]), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}


def rows(out: Path) -> list[dict[str, str]]:
    """The whole rows of ``results.csv`` so far (not one being written)."""
    path = out / "results.csv"
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return [r for r in csv.DictReader(handle) if None not in r.values()]


def recordings(out: Path) -> set[str]:
    """Every run folder under ``runs/``, as the rows name their recordings (each of these
    runs records, and every run keeps its folder: its log); a folder with no recording in it
    counts too."""
    folders = (p for p in (out / "runs").glob("*/*/*") if p.is_dir())
    return {str((p / "recording.rrd").relative_to(out)) for p in folders}


def process_identity(pid: int) -> tuple[int, str, str] | None:
    """(parent pid, state, start time) of a live process; None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text.rsplit(")", 1)[1].split()
    return int(fields[1]), fields[0], fields[19]


def descendants(pid: int) -> dict[int, str]:
    """Every process below ``pid``, with its start time (so a reused pid is not mistaken)."""
    children: dict[int, list[tuple[int, str]]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (found := process_identity(int(entry.name))):
            children.setdefault(found[0], []).append((int(entry.name), found[2]))
    result, todo = {}, [pid]
    while todo:
        for child, started in children.get(todo.pop(), []):
            result[child] = started
            todo.append(child)
    return result


def survivors(processes: dict[int, str], within_s: float = 15.0) -> list[int]:
    deadline = time.monotonic() + within_s
    while True:
        alive = [
            p
            for p, started in processes.items()
            if (found := process_identity(p)) and found[2] == started and found[1] != "Z"
        ]
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.2)


@contextlib.contextmanager
def running_study(out: Path) -> Iterator[tuple[subprocess.Popen, Path]]:
    """The study command started in a session of its own, and the file its stderr goes to
    (not a pipe: orphaned workers would hold it open); whatever happens, nothing of it
    outlives the block."""
    log = out.parent / "stderr.txt"
    with log.open("w") as stderr:
        study = subprocess.Popen(
            study_command(out),
            env=environment(),
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
        )
    try:
        yield study, log
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(study.pid, signal.SIGKILL)
        study.wait()


def interrupt_after_a_new_row(out: Path, signum: int) -> tuple[int, str, list[dict[str, str]]]:
    """Start the study, wait for one more row than it had, send ``signum`` to the study's
    process alone; its exit status, its stderr, and the rows there were just before the
    signal."""
    before = len(rows(out))
    with running_study(out) as (study, log):
        deadline = time.monotonic() + 300
        while len(rows(out)) <= before:
            assert study.poll() is None, log.read_text()
            assert time.monotonic() < deadline, "no row within 300 s"
            time.sleep(0.1)
        seen = rows(out)
        workers = descendants(study.pid)
        assert len(workers) >= 2  # the pool's two workers at least
        study.send_signal(signum)
        study.wait(timeout=120)
        left = survivors(workers)
    assert left == [], f"workers {left} outlived the study"
    return study.returncode, log.read_text(), seen


def test_a_signalled_study_stops_its_workers_keeps_its_rows_and_resumes(tmp_path):
    out = tmp_path / "study"
    total = len(SCENARIOS) * SEEDS
    kept: list[dict[str, str]] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        status, stderr, seen = interrupt_after_a_new_row(out, signum)
        assert status == 128 + signum, stderr
        assert "Traceback" not in stderr
        message = stderr.strip().splitlines()[-1]
        now = rows(out)
        assert message == (
            f"simgesture study: stopped by {signal.Signals(signum).name}: "
            f"{len(now)} of {total} runs done, in {out / 'results.csv'}; "
            "run the same command again to resume"
        )
        for row in [*kept, *seen]:  # every finished row kept as it was written
            assert row in now
        assert recordings(out) == {r["recording"] for r in now}  # none half-written
        assert len(now) < total  # stopped, not finished
        kept = now
    with running_study(out) as (study, log):
        assert study.wait(timeout=600) == 0, log.read_text()
    final = rows(out)
    keys = [(r["scenario"], r["condition"], r["seed"]) for r in final]
    assert len(keys) == len(set(keys)) == total
    assert all(row in final for row in kept)
    assert recordings(out) == {r["recording"] for r in final}
    assert not any(r["error"] for r in final)


def test_a_study_in_this_process_stops_on_a_signal_and_gives_back_the_handler(
    tmp_path, monkeypatch
):
    real = executors.execute
    done = []

    def then_signalled(task):
        row = real(task)
        done.append(row)
        os.kill(os.getpid(), signal.SIGTERM)  # as if sent while this run finished
        return row

    def unhandled(signum, frame):
        raise AssertionError("the study left SIGTERM to the handler before it")

    monkeypatch.setattr(executors, "execute", then_signalled)
    before = signal.signal(signal.SIGTERM, unhandled)
    spec = StudySpec(
        scenario_files(SCENARIOS), parse_conditions("oracle"), (0, 1), "none", time_limit_s=3.0
    )
    try:
        with pytest.raises(StudyInterrupted, match=r"stopped by SIGTERM: . of 4 runs") as stop:
            run_study(spec, tmp_path, workers=1, progress=False)
        assert signal.getsignal(signal.SIGTERM) is unhandled
    finally:
        signal.signal(signal.SIGTERM, before)
    assert stop.value.exit_status == 128 + signal.SIGTERM
    assert len(done) == 1 and len(rows(tmp_path)) <= 1
    assert not (tmp_path / "report.md").exists()
