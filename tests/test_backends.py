"""The cluster backends run an experiment's runs with the rows of the sequential run: a local Ray
instance, and a local Dask cluster joined through ``DASK_SCHEDULER_ADDRESS`` as an existing one would be."""

import os
import re
import sys
import time

import cloudpickle
import pytest
import ray
from dask.distributed import LocalCluster

import comparison.runner as runner
from comparison import progress
from comparison.experiments._curves import curve_specs, run
from comparison.runner import execute

SPECS = curve_specs(
    ("partially-overlapped", "standard"),
    (40, 70),
    2,
    workspace="paper-nn",
    queries=30,
    learner="sklearn.neighbors:KNeighborsRegressor",
    params={"n_neighbors": 1},
)


@pytest.fixture(scope="module")
def sequential_rows():
    return execute(run, SPECS, jobs=1, backend_name="sequential", progress=False)


# One instance of each for the module: starting Ray or a Dask cluster takes seconds.
@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def local_dask():
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        pytest.MonkeyPatch.context() as patch,
    ):
        patch.setenv("DASK_SCHEDULER_ADDRESS", cluster.scheduler_address)
        yield


def _where(engine):
    """The run, and where it ran: this process's id and whether it is one of the cluster's workers.

    A nested function, so that Ray and Dask pickle it by value (this test module is not importable
    in their workers).
    """

    def located(spec):
        import os

        if engine == "ray":
            import ray

            worker = ray.is_initialized() and ray.get_runtime_context().worker.mode == ray.WORKER_MODE
        else:
            from distributed import get_worker

            try:
                worker = get_worker() is not None
            except ValueError:  # not in a Dask worker
                worker = False
        return {**run(spec), "pid": os.getpid(), "in_worker": worker}

    return located


@pytest.mark.parametrize("engine", ["ray", "dask"])
def test_a_cluster_backend_gives_the_sequential_rows_from_the_clusters_workers(engine, sequential_rows, request):
    request.getfixturevalue(f"local_{engine}")
    handed = []
    rows = execute(
        _where(engine),
        SPECS,
        jobs=2,
        backend_name=engine,
        progress=False,
        on_result=lambda index, result: handed.append(index),
    )
    assert [{k: v for k, v in row.items() if k not in ("pid", "in_worker")} for row in rows] == sequential_rows
    assert sorted(handed) == list(range(len(SPECS)))  # each result handed over once, for rows.jsonl
    # Run by the cluster, not quietly here or by joblib's default processes.
    assert all(row["in_worker"] for row in rows) and os.getpid() not in {row["pid"] for row in rows}


def _stepping(spec):
    """Five steps, each slow enough for the display to poll the run's report between them."""
    steps = []
    progress.follow(5, steps.__len__, unit="steps")
    for step in range(5):
        time.sleep(4 * progress.INTERVAL)
        steps.append(step)
    return {"y": spec["x"]}


@pytest.mark.parametrize("engine", ["ray", "dask"])
def test_a_cluster_backend_shows_its_runs_in_flight(engine, request, monkeypatch, capsys):
    request.getfixturevalue(f"local_{engine}")
    # The workers cannot import this file: its functions travel by value (Ray has its own cloudpickle).
    for pickler in (cloudpickle, ray.cloudpickle):
        pickler.register_pickle_by_value(sys.modules[__name__])
    monkeypatch.setattr(runner, "_terminal", lambda: True)
    specs = [{"procedure": "toy", "x": x, "seed": 0} for x in range(2)]
    assert execute(_stepping, specs, jobs=2, backend_name=engine, description="toy") == [
        {**spec, "y": spec["x"]} for spec in specs
    ]
    err = capsys.readouterr().err
    # Before the first run finished, its steps counted up in the display, read from the worker's reports.
    assert len(set(re.findall(r"toy seed 0:.*?\| (\d)/5 \[", err[: err.index("1/2")]))) >= 2, err[-2000:]
