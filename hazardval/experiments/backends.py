"""Where a sweep's chunks run: local worker processes or an existing dask cluster.

Both backends call ``finish(item, result)`` in the calling process for every chunk, in
completion order; the sweep stores (and checkpoints) each result there.

* Local workers die with their parent: each asks the kernel for ``SIGKILL`` when its
  parent dies (``prctl(PR_SET_PDEATHSIG)`` on Linux; elsewhere a thread that polls the
  parent's pid), so a SIGKILL of ``hazardval sweep`` or ``reproduce`` leaves no worker
  behind.
* Dask failures end within ``timeout`` seconds with one line (:class:`DaskError`): a
  scheduler that cannot be reached, a scheduler that dies, a cluster left without
  workers. The chunks finished until then stay in the checkpoint.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time

from ..errors import ClusterError, HazardvalError

#: Seconds between two health checks of a dask cluster while no chunk finishes.
DASK_POLL = 0.1


class DaskError(ClusterError):
    """The dask cluster failed (unreachable, scheduler lost, no workers)."""


# --------------------------------------------------------------------------- local workers
def die_with_parent(parent_pid: int) -> None:
    """Make this (worker) process die when ``parent_pid`` does.

    On Linux the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``);
    elsewhere a daemon thread checks every second that the parent is still ours.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:  # pragma: no cover - always allowed
            _poll_parent(parent_pid)
    else:  # pragma: no cover - not Linux
        _poll_parent(parent_pid)
    if os.getppid() != parent_pid:  # the parent died before we could ask
        os._exit(1)


def _poll_parent(parent_pid):
    def watch():
        while os.getppid() == parent_pid:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="hazardval-parent-watch", daemon=True).start()


def run_local(tasks, workers, finish, function):
    """Run ``function(*args)`` for every ``(item, args)`` of ``tasks`` in worker processes."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(function, *args): item for item, args in tasks}
        try:
            for future in as_completed(futures):
                finish(futures[future], future.result())
        except BaseException:
            for future in futures:
                future.cancel()
            raise


# --------------------------------------------------------------------------- dask
@contextlib.contextmanager
def _quiet_distributed():
    """Silence distributed's own log (reconnection tracebacks) while a failed client closes.

    distributed configures levels on its child loggers too, so each is silenced.
    """
    names = ["distributed"] + [name for name in logging.root.manager.loggerDict if name.startswith("distributed.")]
    loggers = [logging.getLogger(name) for name in names]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def distributed_module():
    """``dask.distributed``, or one line saying how to install it (it is the optional extra ``[dask]``)."""
    try:
        import distributed
    except ImportError:
        raise ClusterError("a dask scheduler needs dask.distributed, which is not installed",
                           remedy="pip install 'hazardval[dask]'") from None
    return distributed


def connect(scheduler, timeout):
    """A dask client of ``scheduler``, or one line saying why there is none."""
    Client = distributed_module().Client

    try:
        with _quiet_distributed():
            return Client(scheduler, timeout=f"{timeout}s", set_as_default=False)
    except (OSError, TimeoutError) as error:
        reason = (str(error).strip().splitlines() or [type(error).__name__])[0]
        raise DaskError(f"scheduler {scheduler} could not be reached within {timeout:g} s ({reason}); check the "
                        "address and that the scheduler runs, or run without a scheduler") from None


class _Watchdog:
    """Raises :class:`DaskError` once the cluster has had no workers, or no scheduler,
    for ``timeout`` seconds."""

    def __init__(self, client, scheduler, timeout, describe):
        self.client, self.scheduler, self.timeout, self.describe = client, scheduler, timeout, describe
        self.since = None

    def check(self):
        problem = None
        if self.client.status not in ("running", "newly-created"):
            problem = "lost the connection to the scheduler"
        elif not self.client.scheduler_info().get("workers"):
            problem = "has no workers"
        if problem is None:
            self.since = None
            return
        now = time.monotonic()
        self.since = self.since or now
        if now - self.since >= self.timeout:
            raise DaskError(f"dask scheduler {self.scheduler} {problem} for {self.timeout:g} s; {self.describe()}")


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
    as_completed = distributed_module().as_completed

    client = connect(scheduler, timeout)
    failed = True
    try:
        futures = {}
        for item, args in tasks:
            # The sweep's tag keeps two sweeps of this process (e.g. in threads) from
            # sharing the results of same-named chunks.
            key = f"hazardval-{tag}-{item[0]}-{os.getpid()}"
            futures[client.submit(function, *args, key=key, pure=False, retries=3)] = item
        watchdog = _Watchdog(client, scheduler, timeout, describe)
        pending = as_completed(list(futures), loop=client.loop)
        while not pending.is_empty():
            if not pending.has_ready():
                watchdog.check()
                time.sleep(DASK_POLL)
                continue
            future = next(pending)
            if future.status == "cancelled":
                raise DaskError(f"dask scheduler {scheduler} cancelled the sweep's tasks (scheduler lost or "
                                f"restarted); {describe()}")
            finish(futures[future], _result(future, scheduler, timeout, describe))
        failed = False
    finally:
        if failed:
            with _quiet_distributed():
                client.close(timeout=5)
        else:
            client.close(timeout=timeout)


def _result(future, scheduler, timeout, describe):
    from distributed.utils import CancelledError, TimeoutError as DaskTimeout

    if future.status == "error":
        return future.result()  # the task's own exception, raised here
    try:
        return future.result(timeout=timeout)
    except (DaskTimeout, TimeoutError, OSError, CancelledError) as error:
        raise DaskError(f"could not fetch a result from dask scheduler {scheduler} within {timeout:g} s "
                        f"({type(error).__name__}); {describe()}") from None
