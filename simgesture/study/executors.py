"""Where study runs execute: a local process pool, or Ray (a local instance or a cluster).

Both hand each finished row to ``on_row`` as it arrives. A worker process warms up once —
torch pinned to one thread, the model checkpoints loaded — and then runs many missions.
Whatever stops a study (a signal, an error), its workers are ended before it returns.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import Any

from simgesture.recognition.deploy.engines import DEFAULT_ENGINE
from simgesture.study.interrupt import reclaim_signals
from simgesture.study.plan import Condition
from simgesture.study.worker import RunTask, execute, warm_up

OnRow = Callable[[dict[str, Any]], None]


class WorkerDied(OSError):
    """A study's worker process ended without a word (killed, out of memory)."""


def run_local(
    tasks: list[RunTask],
    workers: int,
    conditions: tuple[Condition, ...],
    on_row: OnRow,
    engine: str = DEFAULT_ENGINE,
) -> None:
    """A pool of ``workers`` processes (spawned: no inherited torch threads or env state);
    with one worker, the runs go one after another in this process."""
    if workers <= 1:
        warm_up(conditions, engine)
        for task in tasks:
            on_row(execute(task))
        return
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(tasks)),
        mp_context=get_context("spawn"),
        initializer=_pool_worker,
        initargs=(conditions, engine),
    )
    pending: set[Future] = set()
    try:
        pending = {pool.submit(execute, task) for task in tasks}
        for future in as_completed(pending):
            pending.discard(future)
            on_row(future.result())
    except KeyboardInterrupt:  # a signal: the runs already finished are rows too
        _stop(pool)
        for future in pending:
            if future.done() and not future.cancelled() and future.exception() is None:
                on_row(future.result())
        raise
    except BrokenProcessPool:
        _stop(pool)  # a run never raises (worker.execute): the process itself died
        raise WorkerDied(
            "a worker process died (killed, or out of memory: "
            f"{len(pending)} runs were not finished); the finished runs are kept, and the same "
            "command resumes"
        ) from None
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


def _pool_worker(conditions: tuple[Condition, ...], engine: str) -> None:
    """A pool worker leaves Ctrl-C (which a terminal sends its whole process group) to the
    study, which ends its workers itself."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    warm_up(conditions, engine)


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued runs and end the worker processes now, mid-run (a resumed study does
    those runs again), rather than after every run in progress."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)
        if process.is_alive():
            process.kill()
            process.join()


class RayUnavailable(ImportError):
    pass


def run_ray(
    tasks: list[RunTask],
    workers: int,
    conditions: tuple[Condition, ...],
    on_row: OnRow,
    address: str | None = None,
    engine: str = DEFAULT_ENGINE,
) -> None:
    """The same runs on Ray: ``workers`` actors, each warmed up once, fed the runs as tasks.
    Without ``address`` a local Ray instance is started (and stopped) with ``workers`` CPUs.
    On a cluster, the workers must see the same files (scenarios, checkpoints, the study
    folder) at the same absolute paths: a shared file system."""
    try:
        import ray
        from ray.util import ActorPool
    except ImportError:
        raise RayUnavailable("the ray backend needs Ray: pip install 'simgesture[ray]'") from None

    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            address=address,
            num_cpus=None if address else workers,
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
        reclaim_signals()  # ray.init sets a SIGTERM handler of its own

    @ray.remote(num_cpus=1)
    class StudyWorker:
        def __init__(self, conditions: tuple[Condition, ...], engine: str) -> None:
            warm_up(conditions, engine)

        def run(self, task: RunTask) -> dict[str, Any]:
            return execute(task)

    actors: list[Any] = []
    try:
        # no more actors than runs, nor than the cluster has CPUs: surplus ones never start
        capacity = int(ray.cluster_resources().get("CPU", 1))
        count = max(1, min(workers, len(tasks), capacity))
        actors = [StudyWorker.remote(conditions, engine) for _ in range(count)]
        pool = ActorPool(actors)
        for row in pool.map_unordered(lambda actor, task: actor.run.remote(task), tasks):
            on_row(row)
    finally:
        for actor in actors:  # mid-run ones too, on a cluster as on a local instance
            ray.kill(actor)
        if started_here:
            ray.shutdown()
