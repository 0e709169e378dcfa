"""Where a sweep runs changes nothing: here, on a thread pool, on a Dask cluster; interrupted, it keeps what finished."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ThreadPoolExecutor

import pytest

from turtlelab.errors import ConfigError
from turtlelab.sim.parking import sweep

CASES = dict(n_cases=3, methods=("report",), seed=7)


@pytest.fixture(scope="module")
def serial():
    return sweep(**CASES)


def test_any_executor_gives_the_serial_rows(serial):
    with ThreadPoolExecutor(max_workers=2) as pool:
        threaded = sweep(**CASES, executor=pool)
    assert threaded.rows == serial.rows and threaded.complete and serial.complete
    assert [r["case"] for r in serial.rows] == [0, 1, 2]


def test_a_dask_cluster_gives_the_serial_rows_and_leaves_no_process_behind(serial):
    import distributed  # the scale extra, part of the test extra
    before = set(multiprocessing.active_children())
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster:
        with distributed.Client(cluster) as client:
            on_dask = sweep(**CASES, executor=client.get_executor())
            assert len(client.scheduler_info()["workers"]) == 2
    assert on_dask.rows == serial.rows
    assert set(multiprocessing.active_children()) <= before


def test_an_interrupted_sweep_returns_the_finished_cases_marked_partial(serial):
    def interrupt_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    partial = sweep(**CASES, progress=interrupt_after_two)
    assert not partial.complete and partial.cases_done == 2 and partial.n_cases == 3
    assert partial.rows == serial.rows[:2]
    assert partial.success_rate("report") == sum(r["success"] for r in serial.rows[:2]) / 2


def test_progress_true_draws_a_tqdm_bar(capsys):
    sweep(n_cases=1, methods=("report",), progress=True)
    err = capsys.readouterr().err
    assert "sweep" in err and "1/1" in err


@pytest.mark.parametrize(
    "options, words",
    [
        (dict(executor="dask"), "executor must be a concurrent.futures.Executor"),
        (dict(executor=ThreadPoolExecutor(1), workers=2), "pass workers or executor, not both"),
        (dict(progress="yes"), "progress must be True, False, None or a callable"),
    ],
)
def test_bad_options_are_named(options, words):
    with pytest.raises(ConfigError, match=words):
        sweep(1, methods=("report",), **options)
