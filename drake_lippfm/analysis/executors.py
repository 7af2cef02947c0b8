"""Executors that sweeps run on.

Every sweep in this library takes an optional ``concurrent.futures.Executor``.
``None`` means a local process pool (fork start method, one worker per core);
any ``Executor`` works — a ``ThreadPoolExecutor``, a Dask cluster's
``client.get_executor()`` (or the ``dask.distributed.Client`` itself, which is
converted with :func:`as_executor`; install the ``[distributed]`` extra), or
:class:`SerialExecutor` for debugging. Work is cut
into chunks so a few large tasks, not many tiny ones, cross process boundaries.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "MAX_WORKERS",
    "SerialExecutor",
    "as_executor",
    "check_max_workers",
    "default_workers",
    "executor_scope",
    "map_chunks",
]

#: Most local processes a pool may start (more only with an explicit executor).
MAX_WORKERS = 256


class SerialExecutor(Executor):
    """Runs each task at submission, in this process (no parallelism)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        fut: Future = Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as e:  # noqa: BLE001 - delivered through the future
            fut.set_exception(e)
        return fut


def default_workers() -> int:
    """Number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_max_workers(max_workers) -> int | None:
    """``max_workers`` if it is None or an integer 1 <= value <= :data:`MAX_WORKERS`.

    Sweeps call it before any work, so a bad value fails at once. A pool never
    gets more processes than it has work chunks (see :func:`map_chunks`).
    """
    if max_workers is None:
        return None
    if (
        isinstance(max_workers, bool)
        or not isinstance(max_workers, int)
        or not (1 <= max_workers <= MAX_WORKERS)
    ):
        raise ParameterError(
            "max_workers",
            max_workers,
            f"None (one per core, {default_workers()} here) or an integer 1 <= value <= "
            f"{MAX_WORKERS}",
        )
    return max_workers


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the parent, which cancels the work (no traceback
    from every worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start_workers(pool: ProcessPoolExecutor) -> None:
    """Fork ``pool``'s workers now, holding back a Ctrl-C until they exist.

    A fork-based pool forks all its workers at its first submission. A Ctrl-C
    whose handler runs during a fork raises inside ``os.fork``'s at-fork hooks,
    where Python only prints "Exception ignored" and goes on, so the sweep would
    run to its end. Here SIGINT's handler only notes the signal while the pool
    forks (blocking it would not do: the signal may be taken by another thread);
    after the fork the previous handler gets it (Ctrl-C: ``KeyboardInterrupt``,
    and the caller stops the workers)."""
    if threading.current_thread() is not threading.main_thread():  # handlers: main thread only
        pool.submit(int).result()
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(frame))
    try:
        pool.submit(int).result()
    finally:
        signal.signal(signal.SIGINT, previous)
    if caught:
        if callable(previous):
            previous(signal.SIGINT, caught[0])
        elif previous == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


def as_executor(executor):
    """``executor`` as a ``concurrent.futures.Executor``.

    A ``dask.distributed.Client`` becomes ``client.get_executor()``; an
    ``Executor`` (or None) is returned unchanged. Anything else raises
    :class:`~drake_lippfm.exceptions.ParameterError`.
    """
    if executor is None or isinstance(executor, Executor):
        return executor
    module = type(executor).__module__ or ""
    if module.startswith("distributed") and hasattr(executor, "get_executor"):
        return executor.get_executor()
    raise ParameterError(
        "executor",
        type(executor).__name__,
        "None, a concurrent.futures.Executor or a dask.distributed.Client",
    )


@contextlib.contextmanager
def executor_scope(
    executor: Executor | None = None, max_workers: int | None = None, tasks: int | None = None
) -> Iterator[Executor]:
    """Yield ``executor``, or a local fork-based process pool that is shut down on exit.

    ``max_workers=1`` with no executor gives a :class:`SerialExecutor`; a pool
    has at most ``tasks`` processes (no idle forks). On an exception (Ctrl-C
    included) queued work is cancelled and the workers are stopped at once.
    """
    check_max_workers(max_workers)
    if executor is not None:
        yield as_executor(executor)
        return
    workers = default_workers() if max_workers is None else max_workers
    if tasks is not None:
        workers = max(1, min(workers, int(tasks)))
    if workers == 1:
        yield SerialExecutor()
        return
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("fork"),
        initializer=_ignore_sigint,
    )
    try:
        _start_workers(pool)
        yield pool
    except BaseException:
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()  # the pool's own workers, started above
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    else:
        pool.shutdown(wait=True, cancel_futures=True)


def map_chunks(
    fn: Callable[[Sequence], list],
    items: Sequence,
    *,
    executor: Executor | None = None,
    max_workers: int | None = None,
    chunks: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list:
    """``fn`` applied to contiguous chunks of ``items``; results concatenated in order.

    ``fn`` takes a slice of ``items`` and returns a list of the same length. It
    must be picklable (a module-level function or ``functools.partial``) for
    process pools. ``progress(n)`` is called with the number of items finished
    as each chunk completes.
    """
    n = len(items)
    check_max_workers(max_workers)
    if n == 0:
        return []
    k = chunks if chunks is not None else max(1, 4 * default_workers())
    with executor_scope(executor, max_workers, tasks=min(int(k), n)) as ex:
        k = max(1, min(int(k), n))
        bounds = [(i * n) // k for i in range(k + 1)]
        futures = [ex.submit(fn, items[bounds[i] : bounds[i + 1]]) for i in range(k)]
        out: list = []
        for i, fut in enumerate(futures):
            part = fut.result()
            if len(part) != bounds[i + 1] - bounds[i]:
                raise RuntimeError(
                    f"chunk {i} returned {len(part)} results for {bounds[i + 1] - bounds[i]} items"
                )
            out.extend(part)
            if progress is not None:
                progress(len(part))
        return out
