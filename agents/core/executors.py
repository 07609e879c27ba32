"""Where independent jobs (benchmark cells, tuning workers) run: a local process pool (default)
or a Ray cluster.

Both take a function and a list of cells and yield ``(cell, result)`` as cells finish. A cell is
a deterministic function of its inputs (fixed seeds, one torch thread per worker), so the same
config gives the same numbers on either executor (``tests/test_benchmark.py``, slow test with a
local Ray instance). No cluster code of our own: Ray does the scheduling.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from smc_gym.config import ConfigError

Cell = dict[str, Any]


class LocalExecutor:
    """``jobs`` worker processes (``spawn``: fresh interpreters, so no torch or numba state of
    the caller is inherited), started at the first ``map`` and kept for the later ones (a
    benchmark's training, evaluation and plot jobs share them: a worker's start-up, importing
    torch and loading the compiled kernels, is paid once); ``jobs == 1`` runs the cells in
    this process, one after another. Every job sets what it depends on itself (seeds, one
    torch thread), so a reused worker gives the numbers of a fresh one."""

    def __init__(self, jobs: int = 1) -> None:
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise ConfigError(f"--jobs must be an integer >= 1, got {jobs!r}")
        self.jobs = jobs
        self._pool: ProcessPoolExecutor | None = None

    def map(self, fn: Callable[[Cell], Any], cells: list[Cell]) -> Iterator[tuple[Cell, Any]]:
        if self.jobs == 1 or len(cells) <= 1:
            for c in cells:
                yield c, fn(c)
            return
        if self._pool is None:
            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(max_workers=self.jobs, mp_context=ctx)
        try:
            pending = {self._pool.submit(fn, c): c for c in cells}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield pending.pop(fut), fut.result()
        except BaseException:
            self.close()  # an interrupted map leaves no job running behind the caller's back
            raise

    def close(self) -> None:
        """Stop the worker processes (a later ``map`` starts new ones)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class RayExecutor:
    """Cells as Ray tasks (one CPU each) on the cluster at ``address`` (``"auto"``: the one
    this machine belongs to; ``None``: a local instance)."""

    def __init__(self, address: str | None = None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("--executor ray needs Ray: pip install 'smc-gym[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            kw: dict[str, Any] = {"address": address} if address else {"num_cpus": num_cpus}
            ray.init(include_dashboard=False, log_to_driver=False, **kw)

    def map(self, fn: Callable[[Cell], Any], cells: list[Cell]) -> Iterator[tuple[Cell, Any]]:
        remote = self.ray.remote(num_cpus=1)(fn)
        pending = {remote.remote(c): c for c in cells}
        while pending:
            done, _ = self.ray.wait(list(pending), num_returns=1)
            for ref in done:
                yield pending.pop(ref), self.ray.get(ref)


def make_executor(name: str, jobs: int = 1, address: str | None = None) -> Any:
    if name == "local":
        return LocalExecutor(jobs)
    if name == "ray":
        return RayExecutor(address, num_cpus=jobs if address is None else None)
    raise ConfigError(f"--executor must be local or ray, got {name!r}")
