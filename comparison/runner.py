"""Running an experiment's independent runs, locally or on a cluster, with a progress bar.

Every run is a plain dict of parameters (its seed included) and a function of that dict alone,
so runs can be spread over processes or machines and repeated exactly. joblib carries them:
``loky`` processes by default, or an existing Ray or Dask engine through joblib's backends
(imported only when asked for).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from joblib import Parallel, delayed, parallel_config
from tqdm.auto import tqdm

__all__ = ["BACKENDS", "backend", "execute"]

BACKENDS = ("loky", "threading", "sequential", "ray", "dask")


@contextmanager
def backend(name: str) -> Iterator[None]:
    """joblib's configuration for ``name``; Ray and Dask join their running cluster if one is named.

    Ray connects to ``RAY_ADDRESS`` when set (a local instance otherwise); Dask to
    ``DASK_SCHEDULER_ADDRESS`` (a local cluster otherwise).
    """
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}, got {name!r}")
    if name == "ray":
        try:
            import ray
            from ray.util.joblib import register_ray
        except ImportError as error:
            raise SystemExit("backend 'ray' needs Ray: pip install '.[ray]'") from error
        register_ray()
        if not ray.is_initialized():
            ray.init(address=os.environ.get("RAY_ADDRESS"))
        with parallel_config(backend="ray"):
            yield
    elif name == "dask":
        try:
            from dask.distributed import Client
        except ImportError as error:
            raise SystemExit("backend 'dask' needs Dask: pip install '.[dask]'") from error
        with Client(os.environ.get("DASK_SCHEDULER_ADDRESS")), parallel_config(backend="dask"):
            yield
    elif name == "sequential":
        with parallel_config(backend="sequential"):
            yield
    else:
        with parallel_config(backend=name):
            yield


def execute(
    function: Callable[[dict[str, Any]], dict[str, Any]],
    specs: list[dict[str, Any]],
    *,
    jobs: int = 1,
    backend_name: str = "loky",
    description: str = "runs",
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Run ``function`` on every spec and return its rows, in the order of ``specs``.

    Each row is the spec updated with what the run returned.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs == 0 or jobs < -1:
        raise ValueError(f"jobs must be a positive int or -1 (all cores), got {jobs!r}")
    with backend(backend_name):
        results = Parallel(n_jobs=jobs, return_as="generator")(delayed(function)(spec) for spec in specs)
        rows = []
        with tqdm(total=len(specs), desc=description, unit="run", disable=not progress) as bar:
            for spec, result in zip(specs, results, strict=True):
                rows.append({**spec, **result})
                bar.update()
    return rows
