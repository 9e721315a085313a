"""Where a sweep's chunks run: in this process (one after the other, or on threads), or on Dask
(an embedded local cluster of one process per core, or an existing cluster given by its
scheduler's address).

Each task is `run_chunk(config_json, index)`: the worker rebuilds the sweep from the validated
configuration (once per process, or per thread) and returns the chunk's parameters and
metrics, which this process writes. The batch kernel releases the GIL, so threads run
chunks side by side without the seconds a cluster takes to start; the Python part of a
chunk (drawing its values, building a controller per trajectory when controller parameters
vary) holds it. A Dask worker that dies loses only its tasks in flight, which Dask runs
again on another worker; each chunk's result comes back once.

Threads and Dask keep a few tasks per worker in flight, not every chunk: neither this
process nor the cluster holds more than those results, whatever the size of the sweep.
"""

from __future__ import annotations

import hashlib
import itertools
import logging
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from types import TracebackType
from typing import Any, TypeVar

from fotsm._validation import positive_int
from fotsm.errors import ConfigurationError
from fotsm.files.experiment_schema import ExperimentConfig
from fotsm.studies.sweep.study import ChunkResult, Study, run_chunk

CONNECT_TIMEOUT = "5s"
SCHEMES = ("tcp", "tls", "ws", "wss")
#: The most workers (threads or processes) a run starts on this machine.
MAX_WORKERS = 1024


def worker_count(workers: object) -> int | None:
    """`workers` (None: all cores; 0: this process) if it is a count a run can start, or an
    error naming `--workers`."""
    return None if workers is None else positive_int("--workers", workers, minimum=0, maximum=MAX_WORKERS)


#: Tasks in flight per worker: one running, one ready to start when it ends.
IN_FLIGHT = 2
_thread = threading.local()
Item = TypeVar("Item")
Outcome = TypeVar("Outcome")


def scheduler_address(address: str) -> str:
    """`address` if it is a scheduler address Dask can connect to (scheme://host:port)."""
    from distributed.comm.addressing import parse_address, parse_host_port

    if not isinstance(address, str):
        raise ConfigurationError(f"--scheduler must be an address such as tcp://host:8786; got {address!r}")
    try:
        scheme, location = parse_address(address)
        if scheme not in SCHEMES:
            raise ValueError(f"the scheme {scheme!r} is not one of {', '.join(SCHEMES)}")
        parse_host_port(location)
    except ValueError as error:
        raise ConfigurationError(f"--scheduler {address!r} is not a scheduler address such as tcp://host:8786: {error}") from None
    return address


class InlineExecutor:
    """Runs the chunks one after the other in this process (no Dask): one core."""

    description = "in this process"
    #: Tasks it runs at a time.
    slots = 1

    def __enter__(self) -> InlineExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(self, config_json: str, indices: Iterable[int]) -> Iterator[ChunkResult]:
        """Each chunk's result, in order."""
        for index in indices:
            yield run_chunk(config_json, index)

    def map_unordered(self, function: Callable[[Item], Outcome], items: Iterator[Item]) -> Iterator[tuple[Item, Outcome]]:
        """Each item with its outcome, one after the other; the next item is drawn only after
        the previous outcome has been consumed."""
        for item in items:
            yield item, function(item)


def run_chunk_on_thread(config_json: str, index: int) -> ChunkResult:
    """Chunk `index`, by this thread's own study (its batch kernel's scratch arrays are its own)."""
    study = getattr(_thread, "study", None)
    if study is None or study.config_json != config_json:
        study = _thread.study = Study(ExperimentConfig.model_validate_json(config_json))
    return study.run_chunk(index)


class ThreadExecutor:
    """Runs the chunks on `threads` threads of this process, yielding results as they finish."""

    def __init__(self, threads: int | None = None) -> None:
        self.threads = worker_count(threads) or os.cpu_count() or 1
        self.pool: ThreadPoolExecutor | None = None

    @property
    def description(self) -> str:
        """Where the tasks run, in words."""
        return f"in this process, on {self.threads} thread(s)"

    @property
    def slots(self) -> int:
        """Tasks it runs at a time."""
        return self.threads

    def __enter__(self) -> ThreadExecutor:
        self.pool = ThreadPoolExecutor(self.threads, thread_name_prefix="fotsm-sweep")
        return self

    def __exit__(self, *exc: object) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
        self.pool = None

    def run(self, config_json: str, indices: Iterable[int]) -> Iterator[ChunkResult]:
        """Each chunk's result as it finishes, `IN_FLIGHT` tasks per thread submitted at a time."""
        assert self.pool is not None, "use the executor in a with block"
        waiting, running = iter(indices), set[Future[ChunkResult]]()
        try:
            while True:
                for index in itertools.islice(waiting, IN_FLIGHT * self.threads - len(running)):
                    running.add(self.pool.submit(run_chunk_on_thread, config_json, index))
                if not running:
                    return
                finished, running = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield future.result()
        finally:
            for future in running:
                future.cancel()


class DaskExecutor:
    """Runs the chunks as Dask tasks, yielding results as they finish.

    With `scheduler` (an address such as tcp://host:8786) it connects to that cluster, whose
    workers must have fotsm installed; otherwise it starts a local cluster of `workers`
    processes (all cores by default) with one thread each, and stops it afterwards. Entered
    again while open, it keeps the same cluster until the outermost `with` ends.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        if scheduler is not None and workers is not None:
            raise ConfigurationError("give --scheduler (an existing cluster) or --workers (a local one), not both")
        if worker_count(workers) == 0:
            raise ConfigurationError(f"--workers must be >= 1 for Dask (0 runs in this process); got {workers}")
        self.scheduler = None if scheduler is None else scheduler_address(scheduler)
        self.workers = workers or os.cpu_count() or 1
        self.client: Any = None
        self.cluster: Any = None
        self.depth = 0

    @property
    def description(self) -> str:
        """Where the tasks run, in words."""
        if self.scheduler is not None:
            return f"on the Dask cluster at {self.scheduler}"
        return f"on a local Dask cluster of {self.workers} worker process(es)"

    def __enter__(self) -> DaskExecutor:
        if self.client is None:  # else entered again (a tune's trials, then its validation sweep)
            self.client, self.cluster = self._connect()
        self.depth += 1
        return self

    @property
    def slots(self) -> int:
        """Tasks it runs at a time: the cluster's worker threads (known once entered), else
        the workers asked for."""
        if self.client is None:
            return self.workers
        return max(1, sum(self.client.nthreads().values()))

    def _connect(self) -> tuple[Any, Any]:
        """A client of the cluster at the scheduler's address, or of a new local cluster."""
        from distributed import Client, LocalCluster

        if self.scheduler is not None:
            try:
                return Client(self.scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False), None
            except (OSError, TimeoutError, ValueError, TypeError) as error:
                raise ConfigurationError(f"cannot reach the Dask scheduler at {self.scheduler!r}: {error}") from None
        cluster = LocalCluster(
            n_workers=self.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
        return Client(cluster, set_as_default=False), cluster

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        self.depth -= 1
        if self.depth > 0:
            return
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None

    def run(self, config_json: str, indices: Iterable[int]) -> Iterator[ChunkResult]:
        """Each chunk's result as it finishes, `IN_FLIGHT` tasks per worker thread submitted
        at a time; a result is released on the cluster once it is here."""
        from distributed import as_completed

        key = "fotsm-chunk-" + hashlib.sha256(config_json.encode("utf-8")).hexdigest()[:16]
        slots = IN_FLIGHT * self.slots
        waiting, running = iter(indices), set[Any]()
        finished = as_completed(loop=self.client.loop)

        def submit(count: int) -> None:
            for index in itertools.islice(waiting, count):
                future = self.client.submit(run_chunk, config_json, index, key=f"{key}-{index}", pure=False)
                running.add(future)
                finished.add(future)

        submit(slots)
        try:
            for future in finished:
                running.discard(future)
                result = future.result()
                future.release()
                yield result
                submit(1)
        finally:
            self.client.cancel(list(running))

    def map_unordered(self, function: Callable[[Item], Outcome], items: Iterator[Item]) -> Iterator[tuple[Item, Outcome]]:
        """Each item with its outcome as the tasks finish, one task in flight per worker thread:
        a new item is drawn from `items` only after an outcome has been consumed, so a caller
        that chooses items from the outcomes so far (an optimiser's ask and tell) sees them."""
        from distributed import as_completed

        slots = self.slots
        pending: dict[Any, Item] = {}
        finished = as_completed(loop=self.client.loop)

        def submit(item: Item) -> None:
            future = self.client.submit(function, item, pure=False)
            pending[future] = item
            finished.add(future)

        for item in itertools.islice(items, slots):
            submit(item)
        try:
            for future in finished:
                item = pending.pop(future)
                yield item, future.result()
                for following in itertools.islice(items, 1):
                    submit(following)
        finally:
            self.client.cancel(list(pending))
