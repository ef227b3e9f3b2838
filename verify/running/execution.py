"""Executors for sweeps: serial, a process pool, or dask.distributed, behind one interface.

Every task receives its own child of one :class:`numpy.random.SeedSequence` (see
:func:`child_seeds`), so a run's numbers do not depend on the executor or on the number of workers.
:func:`run_tasks` yields results as they finish; on ``KeyboardInterrupt`` (Ctrl-C, or SIGTERM
turned into it by :func:`sigterm_as_interrupt`) it cancels what has not started, and the process
pool of :func:`executor` terminates its workers at once (the tasks in flight are abandoned, not
waited for), so a caller that saves each result as it arrives keeps every finished one and stops
within a second. Pool workers ignore SIGINT (the parent stops them) and exit when their parent
dies, SIGKILL included (``PR_SET_PDEATHSIG`` on Linux, and a thread watching the parent pid).

Seeds, one rule for the whole verification: a run has an integer root seed (:func:`root_seed` turns
whatever a caller passes as ``rng`` into it, and it is reported so that the run can be repeated),
and the stream of the task with key ``(k1, k2, ...)`` is ``SeedSequence(root, spawn_key=(k1, k2,
...))`` (:func:`derive_seed`; a string key word is its CRC-32). Child ``i`` of :func:`child_seeds`
is the task with key ``(i,)``, which is exactly ``SeedSequence(root).spawn(n)[i]``.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import multiprocessing as mp
import numbers
import os
import signal
import sys
import threading
import time
import zlib
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

from zeta_theory.validation import short_repr

__all__ = [
    "DASK_CONNECT_TIMEOUT",
    "LOCAL_DASK_WORKERS",
    "PARENT_POLL_S",
    "SerialExecutor",
    "child_seeds",
    "derive_seed",
    "executor",
    "root_seed",
    "run_tasks",
    "sigterm_as_interrupt",
]

#: workers of ``--dask local`` (a LocalCluster of processes, one thread each)
LOCAL_DASK_WORKERS = 2

#: how long joining a ``--dask`` scheduler address may take before it counts as unreachable
DASK_CONNECT_TIMEOUT = "10s"


class SerialExecutor(cf.Executor):
    """Runs each task in the calling process when it is submitted (the ``--workers 1`` case)."""

    def submit(self, fn, /, *args, **kwargs):
        """Run ``fn(*args, **kwargs)`` now; a future holding its result or its exception."""
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except KeyboardInterrupt:
            raise
        except BaseException as exc:
            fut.set_exception(exc)
        return fut


#: how often a pool worker checks that its parent is still alive (seconds)
PARENT_POLL_S = 0.25


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL_S)
        if os.getppid() != parent:  # reparented: the run is gone, so is this worker
            os._exit(1)


def _worker_init(parent: int) -> None:
    """Initializer of the process pool's workers: Ctrl-C is the parent's to handle (it terminates
    the workers), and a worker exits as soon as its parent dies, however it dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            PR_SET_PDEATHSIG = 1
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watcher thread does it
            pass
    if os.getppid() != parent:  # the parent died before the line above took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="watch-parent", daemon=True).start()


def _stop_pool(ex: cf.ProcessPoolExecutor) -> None:
    """Cancel what has not started and terminate the workers now (tasks in flight are abandoned)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    ex.shutdown(wait=False, cancel_futures=True)
    deadline = time.monotonic() + 1.0
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()


def root_seed(rng: Any = None) -> int:
    """The integer root seed of a run, from what a caller passes as ``rng``.

    A non-negative int is the seed itself. A ``SeedSequence`` gives its first 64-bit state word
    halved to 63 bits, a ``Generator`` draws an integer in ``[0, 2**63 - 1)`` (advancing it), and
    ``None`` takes fresh entropy (a new ``SeedSequence()``'s 63-bit word). A negative int raises
    ValueError, anything else TypeError.
    """
    if rng is None:
        rng = np.random.SeedSequence()
    if isinstance(rng, np.random.SeedSequence):
        return int(rng.generate_state(1, np.uint64)[0] >> np.uint64(1))
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**63 - 1))
    if isinstance(rng, numbers.Integral) and not isinstance(rng, bool):
        if rng < 0:
            raise ValueError(f"rng={rng!r} must be a non-negative seed")
        return int(rng)
    raise TypeError(f"rng={short_repr(rng)} must be None, a non-negative int, a SeedSequence or a Generator")


def _key_word(k: int | str) -> int:
    return zlib.crc32(k.encode()) if isinstance(k, str) else int(k)


def derive_seed(seed: Any, *key: int | str) -> np.random.SeedSequence:
    """The stream of the task with key ``key`` under the root ``seed`` (an int, or the entropy of
    a SeedSequence): ``SeedSequence(seed, spawn_key=key)``, a string key word by its CRC-32.

    ``seed=None`` takes fresh entropy at each call; draw the root once with :func:`root_seed`."""
    return np.random.SeedSequence(seed, spawn_key=tuple(_key_word(k) for k in key))


def child_seeds(seed: int | None, n: int) -> list[np.random.SeedSequence]:
    """``n`` independent streams, one per task in task order: ``derive_seed(seed, i)``, the same
    as ``SeedSequence(seed).spawn(n)`` (for ``seed=None`` one fresh entropy shared by all)."""
    entropy = np.random.SeedSequence(seed).entropy
    return [derive_seed(entropy, i) for i in range(int(n))]


@contextlib.contextmanager
def executor(workers: int | None = None, dask: str | None = None) -> Iterator[cf.Executor]:
    """Yield a ``concurrent.futures`` executor.

    ``dask="local"`` starts a ``LocalCluster`` with ``workers`` (default 2) single-threaded
    worker processes; any other ``dask`` string is a scheduler address to join. Otherwise
    ``workers > 1`` gives a ``ProcessPoolExecutor`` and ``workers in (None, 1)`` a serial executor.
    An unreachable scheduler raises ``ValueError`` naming the address.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1):
        raise ValueError(f"workers={workers!r} must be a whole number >= 1")
    if dask:
        try:
            from dask.distributed import Client, LocalCluster  # lazy: optional dependency (dask)
        except ImportError:  # pragma: no cover - depends on the installation
            raise ValueError(f"dask={dask!r} needs dask.distributed: pip install 'zeta-theory[dask]'") from None

        cluster = None
        procs: list = []  # the local cluster's worker processes (children of this process)
        try:
            if dask == "local":
                before = {p.pid for p in mp.active_children()}
                cluster = LocalCluster(
                    n_workers=workers or LOCAL_DASK_WORKERS,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                )
                client = Client(cluster)
                procs = [p for p in mp.active_children() if p.pid not in before]
            else:
                client = Client(dask, timeout=DASK_CONNECT_TIMEOUT)
        except Exception as exc:  # unreachable, or an address dask cannot use (unknown or unusable scheme)
            if cluster is not None:
                cluster.close()
            why = " ".join(str(exc).split()) or type(exc).__name__
            raise ValueError(
                f"dask={dask!r}: cannot reach the scheduler ({why}); give 'local' or an address such as tcp://HOST:8786"
            ) from None
        try:
            yield client.get_executor()
        except BaseException:  # an interrupt: do not wait for the tasks in flight
            for p in procs:
                with contextlib.suppress(Exception):
                    p.terminate()
            with contextlib.suppress(Exception):
                client.close(timeout=1)
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close(timeout=1)
            raise
        client.close()
        if cluster is not None:
            cluster.close()
    elif workers is not None and workers > 1:
        ex = cf.ProcessPoolExecutor(
            max_workers=int(workers),
            mp_context=mp.get_context("spawn"),
            initializer=_worker_init,
            initargs=(os.getpid(),),
        )
        try:
            yield ex
        except BaseException:  # an interrupt (or a failing task): stop now, do not wait for the tasks in flight
            _stop_pool(ex)
            raise
        ex.shutdown(wait=True)
    else:
        yield SerialExecutor()


def run_tasks(fn: Callable[..., Any], tasks: Iterable[tuple[Any, tuple]], ex: cf.Executor) -> Iterator[tuple[Any, Any]]:
    """Submit ``fn(*args)`` for each ``(key, args)`` and yield ``(key, result)`` as each finishes.

    With the serial executor the tasks run one after another in order, so each result can be saved
    before the next task starts. On an interrupt, pending futures are cancelled and the interrupt
    propagates.
    """
    if isinstance(ex, SerialExecutor):
        for key, args in tasks:
            yield key, fn(*args)
        return
    futures = {}
    try:
        for key, args in tasks:
            futures[ex.submit(fn, *args)] = key
        for fut in cf.as_completed(futures):
            yield futures[fut], fut.result()
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises ``KeyboardInterrupt`` like Ctrl-C (main thread only)."""

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
