"""The realisations of one or several Monte Carlo stores on one Dask pool, as they complete.

A study (an identification's candidate stores, a robust optimisation's grid points) is a
sequence of stores; feeding their realisations to the pool store after store, each store
waiting for its slowest task, would leave workers idle at every store's tail.  Here the stores
are one stream of tasks: the next store's realisations are submitted while the current one's
last tasks still run, so every worker stays busy until the study's own end.  A realisation is a
pure function of (model, uncertainty, seed, index), so neither the grouping into tasks nor the
order of completion changes any number.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Hashable, Iterator

import numpy as np

from drillstring.stochastic.uncertainty import Uncertainty, realisation

__all__ = ["TASK_SECONDS", "Group", "results"]

#: Seconds of computing a Dask task aims at: short realisations are grouped so that the
#: scheduler's, the client's and the worker's per-task costs (a few ms each) stay small.
TASK_SECONDS = 1.0
#: Realisations known ahead, in tasks per worker: the next store is opened (locked, created,
#: its deterministic response computed by the driver) while the current store's last tasks
#: run, and the tasks' sizes are balanced over what is known.
LOOKAHEAD_TASKS = 4

#: One store's pending realisations: (key, model adapter, uncertainty, seed, indices).
Group = tuple[Hashable, object, Uncertainty, int, list[int]]


def _realisations(model, unc: Uncertainty, seed: int, indices: list[int]) -> list[dict]:
    """Several realisations of one store in one Dask task."""
    return [realisation(model, unc, seed, i) for i in indices]


def results(groups: Iterator[Group], client) -> Iterator[tuple[Hashable, dict]]:
    """(key, realisation) of every group's indices as they complete on Dask.

    ``groups`` is consumed lazily, a group once the realisations already known fill fewer
    than LOOKAHEAD_TASKS tasks per worker.  About two tasks per worker are kept in flight (so
    a worker never waits for the next and the scheduler never holds the whole study).  The
    first tasks hold one realisation each; later ones group consecutive indices of one store
    so that a task lasts about TASK_SECONDS (from the realisations' measured wall times), but
    never more than an even share of what is known to be left, so the end of the study stays
    balanced.  Each store's model is scattered to the workers once, when its first task is
    submitted, and released after its last."""
    from concurrent.futures import CancelledError

    from dask.distributed import KilledWorker, as_completed

    todo: deque[tuple[Hashable, int]] = deque()
    stores: dict = {}     # key -> [model, unc, seed, scattered model, tasks not yet finished]
    chunk_of: dict = {}   # future -> (key, indices)
    resubmitted: dict[tuple, int] = {}
    queue = as_completed()
    size, seconds, checked, n_workers = 1, None, 0.0, 1
    exhausted = False

    def pull() -> bool:
        nonlocal exhausted
        for key, model, unc, seed, indices in groups:
            if indices:
                stores[key] = [model, unc, seed, client.scatter(model, broadcast=True), 0]
                todo.extend((key, i) for i in indices)
                return True
        exhausted = True
        return False

    def submit(key, chunk: list[int]) -> None:
        _, unc, seed, shared, _ = stores[key]
        fut = client.submit(_realisations, shared, unc, seed, chunk, pure=False, retries=2)
        stores[key][4] += 1
        chunk_of[fut] = (key, chunk)
        queue.add(fut)

    def refill() -> None:
        nonlocal checked, n_workers
        if time.monotonic() - checked > 2.0:   # the cluster may grow or shrink
            n_workers = max(1, sum(client.nthreads().values()))
            checked = time.monotonic()
        while len(chunk_of) < 2 * n_workers:
            while not exhausted and len(todo) < LOOKAHEAD_TASKS * n_workers * size:
                if not pull():
                    break
            if not todo:
                return
            share = max(1, len(todo) // (2 * n_workers))
            key, first = todo.popleft()
            chunk = [first]
            while todo and todo[0][0] == key and len(chunk) < min(size, share):
                chunk.append(todo.popleft()[1])
            submit(key, chunk)

    refill()
    for fut in queue:
        key, chunk = chunk_of.pop(fut)
        stores[key][4] -= 1
        try:
            batch = fut.result()
        except (CancelledError, KilledWorker, OSError):
            # A worker died and took a task (or the scattered model) with it: Dask's own
            # retries do not cover a cancelled future.  Resubmit these indices (same seeds, so
            # the same numbers), a few times at most.
            tries = resubmitted[key, chunk[0]] = resubmitted.get((key, chunk[0]), 0) + 1
            if tries > 3:
                raise
            stores[key][3] = client.scatter(stores[key][0], broadcast=True)
            submit(key, chunk)
            continue
        fut.release()
        if stores[key][4] == 0 and not (todo and todo[0][0] == key):   # todo: store order
            del stores[key]   # its last task: the workers may drop its model
        times = [r["wall_time_s"] for r in batch if "wall_time_s" in r]
        if times:
            t = float(np.median(times))
            seconds = t if seconds is None else 0.5 * (seconds + t)
            size = max(1, int(TASK_SECONDS / max(seconds, 1e-6)))
        for res in batch:
            yield key, res
        refill()
