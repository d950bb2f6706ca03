"""Where jobs run: one function that maps a job over items, yielding results as they finish.

:func:`map_unordered` is shared by the leaderboard runner (:mod:`benchmarks.run`), the
sweeps (:mod:`benchmarks.sweep`) and the data generator
(:mod:`agents.learning.generate`), so it lives below both and imports neither. Backends:

- ``local``: a ``spawn`` process pool of ``workers`` processes on this machine, or this
  process itself with ``workers=0`` (for debugging).
- ``ray``: one Ray task per item (``num_cpus=1`` each) on a Ray instance: the one this
  process is already connected to; else, with ``address``, the cluster there
  (``"auto"``, ``"ray://head:10001"``, ...); else a new local instance of ``workers``
  CPUs, stopped at the end; with ``workers=0`` and no address, Ray's own choice (the
  cluster of ``ray start`` on this machine or ``RAY_ADDRESS`` if any, else a new
  instance of every CPU). Ray is optional (``pip install -e ".[ray]"``) and imported
  only when this backend is used.

The caller (the *driver*) gets every result back and is the only one that writes
files, so a cluster's nodes need no shared file system. On ``KeyboardInterrupt``
(Ctrl-C, SIGINT) the pending jobs are dropped, the results that had already finished
are still yielded, the workers are stopped, and the interrupt is raised again.
"""

from __future__ import annotations

import concurrent.futures
import importlib.util
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from mrlsp_env.checks import check_int

__all__ = [
    "BACKENDS",
    "RAY_INSTALL_HINT",
    "add_backend_arguments",
    "check_backend",
    "map_unordered",
]

log = logging.getLogger(__name__)

T = TypeVar("T")
R = TypeVar("R")

#: The backends of :func:`map_unordered`.
BACKENDS: tuple[str, ...] = ("local", "ray")
RAY_INSTALL_HINT = 'pip install -e ".[ray]"'


def check_backend(backend: str, workers: int, address: str | None) -> None:
    """Raise ``ValueError`` unless the three settings make sense together.

    Args:
        backend: One of :data:`BACKENDS`.
        workers: Local worker processes (``>= 0``); with ``ray``, the CPUs of a local
            instance that this process starts (0: all of them).
        address: Ray address; only with ``backend="ray"``.

    Raises:
        ValueError: An unknown backend, negative workers, or an address without ray.
        RuntimeError: ``backend="ray"`` and Ray is not installed (checked without
            importing it).
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; allowed: {list(BACKENDS)}")
    check_int("workers", workers, 0)
    if address is not None and backend != "ray":
        raise ValueError(f"address {address!r} needs backend 'ray', got backend {backend!r}")
    if backend == "ray" and importlib.util.find_spec("ray") is None:
        raise RuntimeError(_no_ray_message("no module named 'ray'"))


def _no_ray_message(reason: str) -> str:
    return (
        f"backend 'ray' needs Ray, which is not installed ({reason}); "
        f"install it with `{RAY_INSTALL_HINT}` (on every machine of the cluster)"
    )


def map_unordered(
    fn: Callable[[T], R],
    items: Sequence[T],
    backend: str = "local",
    workers: int = 2,
    address: str | None = None,
) -> Iterator[R]:
    """Yield ``fn(item)`` for every item, in the order the jobs finish.

    Args:
        fn: A picklable (module-level) function; it runs in another process, or on
            another machine with ``ray``.
        items: Its picklable arguments.
        backend: ``"local"`` or ``"ray"`` (see the module docstring).
        workers: Local worker processes (0: in this process); with ``ray`` and no
            address, the CPUs of the local instance started here (0: see above).
        address: Ray address (``None``: the connected or a new local instance).

    Raises:
        ValueError: Bad settings (see :func:`check_backend`).
        RuntimeError: ``ray`` is asked for but not installed.
    """
    check_backend(backend, workers, address)
    if not items:
        return iter(())
    if backend == "ray":
        return _ray_map(_import_ray(), fn, items, workers, address)
    if workers == 0:
        return map(fn, items)
    return _pool_map(fn, items, workers)


def add_backend_arguments(parser: Any, jobs: str = "episodes", workers: int = 2) -> None:
    """Add ``--workers``, ``--backend`` and ``--address`` to an ``argparse`` parser.

    Every command that runs jobs through :func:`map_unordered` (the leaderboard runner,
    ``benchmarks.full``, the sweeps, the data generator) takes these three flags, with
    this help.

    Args:
        parser: An ``argparse.ArgumentParser``.
        jobs: What the jobs are, for the help text (``"episodes"``, ``"maps"``).
        workers: The default of ``--workers``.
    """
    parser.add_argument(
        "--workers",
        type=int,
        default=workers,
        help=(
            f"worker processes (default {workers}); 0 runs the {jobs} in this process (for "
            "debugging). With --backend ray and no --address: the CPUs of the local Ray "
            "instance it starts (0: Ray's choice)"
        ),
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help=(
            f"where the {jobs} run: local (worker processes here) or ray (Ray tasks; "
            'pip install -e ".[ray]"); results do not depend on it'
        ),
    )
    parser.add_argument(
        "--address",
        default=None,
        help="Ray address with --backend ray: auto, or ray://HOST:10001 for a cluster",
    )


# ---- local process pool ---------------------------------------------------------------


#: How often a worker checks that its driver is still alive [s].
PARENT_CHECK_S = 0.5


def _exit_with_parent(parent: int) -> None:
    """Exit this worker when its driver is gone (killed with SIGKILL, say)."""
    while True:
        time.sleep(PARENT_CHECK_S)
        if os.getppid() != parent:
            os._exit(1)  # the driver is gone: nobody will read this worker's results


def _worker_init() -> None:
    """Worker initializer.

    Ctrl-C reaches the whole process group and the driver handles it, so workers ignore
    SIGINT. A driver killed outright (SIGKILL, the OOM killer) cannot stop its workers,
    so each one watches its parent and exits when the driver is gone, instead of
    finishing its job as an orphan.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(
        target=_exit_with_parent, args=(os.getppid(),), name="parent-watch", daemon=True
    ).start()


def _pool_map(fn: Callable[[T], R], items: Sequence[T], workers: int) -> Iterator[R]:
    context = multiprocessing.get_context("spawn")
    pool = concurrent.futures.ProcessPoolExecutor(
        min(workers, len(items)), mp_context=context, initializer=_worker_init
    )
    futures = [pool.submit(fn, item) for item in items]
    yielded: set[concurrent.futures.Future] = set()
    finished = False
    try:
        for future in concurrent.futures.as_completed(futures):
            yielded.add(future)
            yield future.result()
        finished = True
    except KeyboardInterrupt:
        # Results that finished before the interrupt are kept, not run again.
        for future in futures:
            if future not in yielded and future.done() and future.exception() is None:
                yielded.add(future)
                yield future.result()
        raise
    finally:
        if not finished:
            # Interrupted, closed early or failed: jobs in flight may take minutes, so
            # stop their processes instead of waiting for them. The futures are not
            # cancelled first: the pool then fails every pending one with
            # BrokenProcessPool, where a cancelled one would make Python 3.11's pool
            # thread raise InvalidStateError (fixed in later Pythons) and print it.
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
        pool.shutdown(wait=True)


# ---- ray ------------------------------------------------------------------------------


def _import_ray() -> Any:
    try:
        import ray
    except ImportError as err:
        raise RuntimeError(_no_ray_message(str(err))) from err
    return ray


def _ray_map(
    ray: Any, fn: Callable[[T], R], items: Sequence[T], workers: int, address: str | None
) -> Iterator[R]:
    started = False
    if not ray.is_initialized():
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": True}
        if address is None and workers > 0:
            # A private instance of `workers` CPUs ("local": never someone's cluster).
            address, kwargs["num_cpus"] = "local", workers
        ray.init(address=address, **kwargs)
        started = True
    elif address is not None:
        log.info("ray is already initialised in this process; ignoring address %r", address)
    try:
        remote = ray.remote(num_cpus=1)(fn)
        pending = [remote.remote(item) for item in items]
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield ray.get(ref)
        except KeyboardInterrupt:
            if pending:
                done, pending = ray.wait(pending, num_returns=len(pending), timeout=0)
                for ref in pending:
                    ray.cancel(ref, force=True)
                for ref in done:
                    yield ray.get(ref)
            raise
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    finally:
        if started:
            ray.shutdown()
