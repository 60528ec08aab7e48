"""Run a study: plan the runs, skip those already in ``results.csv``, execute the rest on the
chosen backend with a progress line, then write the report. SIGINT or SIGTERM stops the
workers and keeps every finished row: the same study run again resumes."""

from __future__ import annotations

import hashlib
import json
import sys
import time
from pathlib import Path
from typing import Any

from simgesture.jsonio import write_json
from simgesture.missions.scoring import SCORE_TERMS, ScoreSettings
from simgesture.outputs import folder_lock
from simgesture.provenance import code_id, code_version
from simgesture.study.executors import run_local, run_ray
from simgesture.study.interrupt import SignalGuard, StudyInterrupted
from simgesture.study.plan import RECORD_MODES, StudySpec
from simgesture.study.results import KEY_COLUMNS, ResultsTable
from simgesture.study.worker import RunTask, check_models, discard, run_directory, study_row

COLUMNS = [*KEY_COLUMNS, "rule", *SCORE_TERMS, "error", "recording", "log_digest"]
RUNS = "runs"  # the study folder's folder of run folders (each run's log, score, recording)


class StudyProgress:
    """``[done/total] failed F, errors E, ~T s left`` on stderr, redrawn in place on a tty."""

    def __init__(self, total: int, done: list[dict[str, Any]]) -> None:
        self.total, self.done, self.fresh = total, len(done), 0
        self.failed = sum(1 for r in done if not r.get("success"))
        self.errors = 0
        self.started = time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, row: dict[str, Any]) -> None:
        self.done += 1
        self.fresh += 1
        self.errors += bool(row.get("error"))
        self.failed += not row.get("success")
        elapsed = time.perf_counter() - self.started
        left = elapsed / self.fresh * (self.total - self.done)
        filled = int(24 * self.done / self.total)
        line = (
            f"study [{'#' * filled}{'-' * (24 - filled)}] {self.done}/{self.total} runs, "
            f"{self.failed} failed ({self.errors} errors), ~{left:.0f} s left"
        )
        print(
            ("\r" if self.tty else "") + line,
            end="" if self.tty else "\n",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        if self.tty and self.fresh:
            print(file=sys.stderr)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_settings(spec: StudySpec, path: Path, rescored: bool = False) -> None:
    """Refuse to resume a study whose rows were made under other settings: another code
    version (unless its stored logs were just ``rescored`` by this code), another time limit
    or decision rule, an edited scenario, another checkpoint or confusion matrix behind a
    condition."""
    files = {str(c): c.recognizer.file for c in spec.conditions if c.recognizer.file is not None}
    code = code_id(code_version())
    settings = {
        "code": code,
        "time_limit_s": spec.time_limit_s,
        "rule": spec.rule,
        "scenarios": {n: _digest(p) for n, p in sorted(spec.scenarios.items())},
        "files": {c: _digest(f) for c, f in sorted(files.items())},
    }
    if path.exists():
        before = json.loads(path.read_text())
        if before.get("code") != code and not rescored:
            raise ValueError(
                f"{path}: the study's runs were flown by code {before.get('code')}, this is "
                f"{code}: use another --out, or add --rescore to re-score its stored logs by "
                "this code and fly the rest with it"
            )
        for section in ("scenarios", "files"):  # a study may grow; what it had must not change
            changed = [
                k
                for k, v in settings[section].items()
                if k in before.get(section, {}) and before[section][k] != v
            ]
            if changed:
                raise ValueError(
                    f"{path.parent}: resumed with a changed {', '.join(changed)}; use another --out"
                )
        for option, key in (("--time-limit", "time_limit_s"), ("--rule", "rule")):
            if before.get(key) != settings[key]:
                raise ValueError(
                    f"{path.parent}: resumed with another {option} "
                    f"({settings[key]} instead of {before.get(key)}); "
                    "use another --out"
                )
        for section in ("scenarios", "files"):
            settings[section] = {**before.get(section, {}), **settings[section]}
    write_json(path, settings)


def run_study(
    spec: StudySpec,
    out: Path,
    workers: int = 1,
    backend: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
    rescore: bool = False,
) -> ResultsTable:
    """Every run of ``spec`` not yet in ``out/results.csv``; then ``out/report.md``.
    ``rescore``: first score the runs already made again from their stored logs, by this
    code (which may differ from the code that flew them)."""
    with folder_lock(out, "a study"):  # one writer at a time
        return _run_study(spec, out, workers, backend, ray_address, progress, rescore)


def _run_study(
    spec: StudySpec,
    out: Path,
    workers: int,
    backend: str,
    ray_address: str | None,
    progress: bool,
    rescore: bool = False,
) -> ResultsTable:
    if spec.record not in RECORD_MODES:
        raise ValueError(f"--record must be one of {', '.join(RECORD_MODES)}, got {spec.record!r}")
    if backend not in ("local", "ray"):
        raise ValueError(f"--backend must be local or ray, got {backend!r}")
    check_models(spec.conditions, spec.inference)
    out.mkdir(parents=True, exist_ok=True)
    if rescore and (out / "results.csv").exists():
        rescore_table(out)
    check_settings(spec, out / "study.json", rescore)
    table = ResultsTable(out / "results.csv", COLUMNS)
    runs = spec.runs()
    folders = (out / RUNS).resolve()
    done = [table.rows[k] for k in runs if k in table and not table.rows[k].get("error")]
    conditions = {str(c): c for c in spec.conditions}
    tasks = [
        RunTask(
            key,
            conditions[key.condition],
            spec.scenarios[key.scenario],
            folders,
            spec.record,
            spec.camera_fps,
            spec.time_limit_s,
            spec.rule,
            spec.inference,
            spec.export_failures,
        )
        for key in runs
        if key not in table or table.rows[key].get("error")
    ]  # errors: again
    shown = StudyProgress(len(runs), done) if progress else None
    guard = SignalGuard()

    def on_row(row: dict[str, Any]) -> None:
        with guard.held():  # a signal now waits for the row to be whole
            table.append(row)
            if shown is not None:
                shown(row)

    stopped = None
    with guard:  # the workers stopped, the rows kept: then a second signal may end us
        try:
            if tasks and backend == "ray":
                run_ray(tasks, workers, spec.conditions, on_row, ray_address, spec.inference)
            elif tasks:
                run_local(tasks, workers, spec.conditions, on_row, spec.inference)
        except StudyInterrupted as stop:
            stopped = stop
        finally:
            if shown is not None:
                shown.close()
        table.finish()
    if stopped is not None:
        for task in tasks:
            if task.key not in table or table.rows[task.key].get("error"):
                discard(task)
        kept = sum(1 for k in runs if k in table and not table.rows[k].get("error"))
        raise StudyInterrupted(
            stopped.signum,
            f"{stopped}: {kept} of {len(runs)} runs done, "
            f"in {table.path}; run the same command again to resume",
        )
    from simgesture.study.report import write_report

    write_report([table.rows[k] for k in sorted(runs)], out)
    return table


def rescore_table(out: Path, settings: ScoreSettings = ScoreSettings()) -> ResultsTable:
    """Score every run of the study in ``out`` again from its stored log, by this code, and
    write ``results.csv`` and ``report.md`` again (a run whose row is an error is kept as it
    is: it has no log). The study's ``study.json`` then says which code scored it."""
    from simgesture.missions.stored import rescore_run
    from simgesture.study.report import write_report

    table = ResultsTable(out / "results.csv", COLUMNS)
    for key, row in sorted(table.rows.items()):
        if row.get("error"):
            continue
        folder = run_directory(out / RUNS, key)
        score = rescore_run(folder, settings)
        table.rows[key] = study_row(key, score, folder, out / RUNS)
    table.finish()
    table = ResultsTable(out / "results.csv", COLUMNS)  # as it reads back, as a flown table
    settings_file = out / "study.json"
    if settings_file.exists():
        before = json.loads(settings_file.read_text())
        write_json(settings_file, {**before, "code": code_id(code_version())})
    write_report([table.rows[k] for k in sorted(table.rows)], out)
    return table
