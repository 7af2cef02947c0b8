"""Executors: a sweep gives the same results serially, on a process pool and on Dask."""

import functools
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from drake_lippfm.analysis.executors import (
    SerialExecutor,
    as_executor,
    executor_scope,
    map_chunks,
)
from drake_lippfm.analysis.recoverable import simulate_recovery
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import load_params


def _square(chunk, offset=0):
    return [v * v + offset for v in chunk]


def test_map_chunks_order_and_partial():
    """Chunked results come back in input order for any chunk count and executor."""
    items = list(range(23))
    expected = [v * v + 1 for v in items]
    fn = functools.partial(_square, offset=1)
    for ex in (SerialExecutor(), ThreadPoolExecutor(2)):
        for chunks in (1, 5, 23, 100):
            assert map_chunks(fn, items, executor=ex, chunks=chunks) == expected


def test_as_executor_rejects_non_executors():
    """Only Executors, Dask clients and None are accepted."""
    assert as_executor(None) is None
    ex = SerialExecutor()
    assert as_executor(ex) is ex
    with pytest.raises(ParameterError, match="Executor"):
        as_executor(object())


def test_dask_local_cluster_matches_local_run():
    """A small recovery sweep (Drake Simulator per state) on a LocalCluster with
    processes equals the serial run, both with the Client and its executor."""
    distributed = pytest.importorskip("dask.distributed")
    params = load_params("default")
    states = np.array(
        [
            [0.05, 0.0, 0.0, 0.0],
            [-0.05, 0.0, 0.2, 0.0],
            [0.3, 0.0, 1.0, 0.0],  # leaning and falling forward: fell
            [0.1, 0.1, -0.3, 0.0],
            [-0.2, 0.0, -0.5, 0.0],
            [0.0, 0.0, 0.4, 0.0],
        ]
    )
    local = simulate_recovery(params, states, executor=SerialExecutor())
    assert local.any() and not local.all()  # the sweep has both outcomes
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        via_client = simulate_recovery(params, states, executor=client)
        via_executor = simulate_recovery(params, states, executor=client.get_executor())
    np.testing.assert_array_equal(via_client, local)
    np.testing.assert_array_equal(via_executor, local)


def _pids(chunk):
    import os

    return [os.getpid()] * len(chunk)


def test_pool_never_forks_more_processes_than_work():
    """`max_workers=1000` is refused at once (it used to fork 1000 processes for 4
    samples); a pool of 2 for 3 items in 2 chunks uses at most 2 processes, none of
    them this one."""
    import os

    with pytest.raises(ParameterError, match="max_workers"):
        map_chunks(_pids, list(range(4)), max_workers=1000)
    for bad in (0, -1, 2.5, True, "2"):
        with pytest.raises(ParameterError, match="max_workers"):
            map_chunks(_pids, [1], max_workers=bad)
    pids = map_chunks(_pids, [1, 2, 3], max_workers=2, chunks=2)
    assert 1 <= len(set(pids)) <= 2 and os.getpid() not in pids


def test_ctrl_c_while_the_pool_forks_is_raised_not_lost():
    """A SIGINT whose handler runs inside os.fork's at-fork hooks (where Python
    prints "Exception ignored" and goes on) still stops the sweep: executor_scope
    raises KeyboardInterrupt once the pool's workers exist, and its body never
    runs."""
    import os
    import signal

    armed = [True]

    def interrupt_once_in_the_fork():
        if armed[0]:
            armed[0] = False
            signal.raise_signal(signal.SIGINT)

    os.register_at_fork(after_in_parent=interrupt_once_in_the_fork)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    ran = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with executor_scope(max_workers=2) as pool:
                ran.append(pool.submit(abs, -1).result())
    finally:
        armed[0] = False
        signal.signal(signal.SIGINT, previous)
    assert ran == [] and armed == [False]
