"""Where study runs execute: a local process pool, or Ray (a local instance or a cluster).

Both hand each finished row to ``on_row`` as it arrives. A worker process warms up once —
torch pinned to one thread, the model checkpoints loaded — and then runs many missions.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from typing import Any

from simgesture.study.worker import RunTask, execute, warm_up

OnRow = Callable[[dict[str, Any]], None]


def run_local(tasks: list[RunTask], workers: int, conditions: tuple[str, ...],
              on_row: OnRow) -> None:
    """A pool of ``workers`` processes (spawned: no inherited torch threads or env state);
    with one worker, the runs go one after another in this process."""
    if workers <= 1:
        warm_up(conditions)
        for task in tasks:
            on_row(execute(task))
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)),
                               mp_context=get_context("spawn"), initializer=warm_up,
                               initargs=(conditions,))
    try:
        for future in as_completed([pool.submit(execute, task) for task in tasks]):
            on_row(future.result())
    except BaseException:
        pool.shutdown(cancel_futures=True)  # stop at once, not after every queued run
        raise
    pool.shutdown()


class RayUnavailable(ImportError):
    pass


def run_ray(tasks: list[RunTask], workers: int, conditions: tuple[str, ...], on_row: OnRow,
            address: str | None = None) -> None:
    """The same runs on Ray: ``workers`` actors, each warmed up once, fed the runs as tasks.
    Without ``address`` a local Ray instance is started (and stopped) with ``workers`` CPUs.
    On a cluster, the workers must see the same files (scenarios, checkpoints, the study
    folder) at the same absolute paths: a shared file system."""
    try:
        import ray
        from ray.util import ActorPool
    except ImportError:
        raise RayUnavailable("the ray backend needs Ray: pip install 'simgesture[ray]'") \
            from None

    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=address, num_cpus=None if address else workers,
                 include_dashboard=False, log_to_driver=False, configure_logging=False)

    @ray.remote(num_cpus=1)
    class StudyWorker:
        def __init__(self, conditions: tuple[str, ...]) -> None:
            warm_up(conditions)

        def run(self, task: RunTask) -> dict[str, Any]:
            return execute(task)

    try:
        # no more actors than runs, nor than the cluster has CPUs: surplus ones never start
        capacity = int(ray.cluster_resources().get("CPU", 1))
        actors = max(1, min(workers, len(tasks), capacity))
        pool = ActorPool([StudyWorker.remote(conditions) for _ in range(actors)])
        for row in pool.map_unordered(lambda actor, task: actor.run.remote(task), tasks):
            on_row(row)
    finally:
        if started_here:
            ray.shutdown()

