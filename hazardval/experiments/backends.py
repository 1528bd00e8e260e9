"""Where a sweep's chunks run: local worker processes or an existing dask cluster.

Both backends call ``finish(item, result)`` in the calling process for every chunk, in
completion order; the sweep stores (and checkpoints) each result there. Local workers die
with their parent, so a SIGKILL of ``hazardval sweep`` or ``reproduce`` leaves no worker
behind, and Ctrl-C lets the running chunks finish (a second one stops at once). Dask
failures end within ``timeout`` seconds with one line (:class:`DaskError`): an unreachable
or silent scheduler, a peer that is no dask scheduler, a lost scheduler, no workers.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import signal
import sys
import time

from ..errors import ClusterError

#: Seconds between two health checks of a dask cluster while no chunk finishes.
DASK_POLL = 0.1


class DaskError(ClusterError):
    """The dask cluster failed (unreachable, scheduler lost, no workers)."""


# --------------------------------------------------------------------------- local workers
def die_with_parent(parent_pid: int) -> None:
    """Make this (worker) process die when ``parent_pid`` does (Linux: ``PR_SET_PDEATHSIG``), and
    leave Ctrl-C to the parent."""
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before we could ask
        os._exit(1)
    # Ctrl-C reaches the whole process group: the parent decides (it lets running chunks finish).
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_pool(workers):
    """A pool of ``workers`` processes that die with this one (forked, on Linux, when the first
    task is submitted: they share what this process compiled and built before) and that hold the
    objectives this process registered from files (:mod:`hazardval.model.objective_files`)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..model.objective_files import loaded_files

    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=start_worker,
                               initargs=(os.getpid(), loaded_files()))


def start_worker(parent_pid: int, objective_files=()) -> None:
    """A local worker's start: die with the parent, then load the objective files the parent loaded
    (a spawned worker starts without them; a forked one has them and loads nothing)."""
    from ..model.objective_files import load_in_worker

    die_with_parent(parent_pid)
    load_in_worker(objective_files)


def run_local(tasks, workers, finish, function, pool=None):
    """Run ``function(*args)`` for every ``(item, args)`` of ``tasks`` in worker processes:
    those of ``pool``, which stays open, or of a pool made for this call.

    On KeyboardInterrupt the chunks not started are cancelled and the running ones are
    waited for and handed to ``finish`` before the interrupt is raised again.
    """
    from concurrent.futures import as_completed

    with local_pool(workers) if pool is None else contextlib.nullcontext(pool) as pool:
        futures = {pool.submit(function, *args): item for item, args in tasks}
        handed = set()
        try:
            for future in as_completed(futures):
                finish(futures[future], future.result())
                handed.add(future)
        except KeyboardInterrupt:
            running = [future for future in futures if future not in handed and not future.cancel()]
            try:
                for future in as_completed(running):
                    if future.exception() is None:
                        finish(futures[future], future.result())
            except KeyboardInterrupt:  # a second Ctrl-C: stop now
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.kill()
            raise
        except BaseException:
            for future in futures:
                future.cancel()
            raise


# --------------------------------------------------------------------------- dask
@contextlib.contextmanager
def _quiet_distributed():
    """No log records (distributed's reconnection tracebacks) while a failing client is probed or closed."""
    previous = logging.root.manager.disable  # the caller's own logging.disable level comes back
    logging.disable(logging.CRITICAL)
    try:
        yield
    finally:
        logging.disable(previous)


def _unreachable(scheduler, timeout, error):
    reason = (str(error).strip().splitlines() or [type(error).__name__])[0]
    return DaskError(f"scheduler {scheduler} could not be reached within {timeout:g} s ({reason})",
                     remedy="check the address and that the scheduler runs, or run without a scheduler")


def _probe(distributed, scheduler, timeout):
    """Ask ``scheduler`` who it is, connection and answer within ``timeout`` seconds (in a thread of
    its own: the caller may be inside a running event loop, e.g. a notebook)."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor

    async def identity():
        comm = await distributed.comm.connect(scheduler, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    with _quiet_distributed(), ThreadPoolExecutor(1) as pool:
        try:
            answer = pool.submit(asyncio.run, asyncio.wait_for(identity(), timeout)).result()
        except (OSError, TimeoutError) as error:  # asyncio.TimeoutError is TimeoutError from Python 3.11
            raise _unreachable(scheduler, timeout, error if str(error) else TimeoutError("no answer")) from None
        except Exception as error:  # noqa: BLE001 - whatever a foreign peer makes the protocol raise
            answer = error
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise DaskError(f"{scheduler} is not a dask scheduler (it answered the handshake with "
                        f"{type(answer).__name__})",
                        remedy="check the address (the scheduler's port, usually 8786), or run without a scheduler")


def run_dask(tasks, scheduler, finish, function, *, tag="", timeout=30.0, describe=lambda: ""):
    """Run ``function(*args)`` for every ``(item, args)`` of ``tasks`` on a dask cluster.

    Parameters
    ----------
    tasks : list of (item, args)
    scheduler : str
        Address of the scheduler.
    finish : callable
        ``finish(item, result)``, called here in completion order.
    function : callable
        A top-level function the workers can import.
    tag : str
        Part of every task key (keys are global on the scheduler).
    timeout : float
        Seconds allowed to connect, and without scheduler or workers, before :class:`DaskError`.
    describe : callable
        Returns the end of the error line (what was kept, how to resume).
    """
    try:  # dask.distributed is the optional extra [dask]
        import distributed
        from distributed.utils import CancelledError, TimeoutError as DaskTimeout
    except ImportError:
        raise ClusterError("a dask scheduler needs dask.distributed, which is not installed",
                           remedy="pip install 'hazardval[dask]'") from None

    # The scheduler must first answer an identity request within timeout (connection and handshake
    # together): a peer that never answers, or answers as no dask scheduler does, gets no client.
    _probe(distributed, scheduler, timeout)
    try:
        with _quiet_distributed():
            client = distributed.Client(scheduler, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError) as error:
        raise _unreachable(scheduler, timeout, error) from None
    try:
        # Task keys are global on the scheduler (a repeated key returns the first result): every
        # task of every call gets a key of its own.
        call = secrets.token_hex(8)
        futures = {client.submit(function, *args, key=f"hazardval-{tag}-{call}-{i:06d}", pure=False, retries=3): item
                   for i, (item, args) in enumerate(tasks)}
        since = None  # since when the cluster has had no scheduler or no workers
        pending = distributed.as_completed(list(futures), loop=client.loop)
        while not pending.is_empty():
            if not pending.has_ready():
                problem = None
                if client.status not in ("running", "newly-created"):
                    problem = "lost the connection to the scheduler"
                elif not client.scheduler_info().get("workers"):
                    problem = "has no workers"
                since = None if problem is None else since or time.monotonic()
                if problem and time.monotonic() - since >= timeout:
                    raise DaskError(f"dask scheduler {scheduler} {problem} for {timeout:g} s; {describe()}")
                time.sleep(DASK_POLL)
                continue
            future = next(pending)
            if future.status == "cancelled":
                raise DaskError(f"dask scheduler {scheduler} cancelled the sweep's tasks (scheduler lost or "
                                f"restarted); {describe()}")
            if future.status == "error":
                future.result()  # the task's own exception, raised here
            try:
                result = future.result(timeout=timeout)
            except (DaskTimeout, TimeoutError, OSError, CancelledError) as error:
                raise DaskError(f"could not fetch a result from dask scheduler {scheduler} within {timeout:g} s "
                                f"({type(error).__name__}); {describe()}") from None
            finish(futures[future], result)
    except BaseException:
        with _quiet_distributed():
            client.close(timeout=5)
        raise
    client.close(timeout=timeout)
