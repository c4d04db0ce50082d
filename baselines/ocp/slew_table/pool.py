"""Worker processes of the slew lookup table: solve instances, and leave none behind.

A run of thousands of instances is killed sometimes (Ctrl-C, a job scheduler's SIGTERM, an
out-of-memory SIGKILL). Whatever kills the parent, no worker may outlive it:

* SIGINT and SIGTERM reach the parent as ``RunInterrupted`` (SIGINT also reaches the whole
  foreground process group, so workers ignore it and leave the decision to the parent); the
  parent then cancels what is queued and terminates the workers before it returns.
* SIGKILL cannot be caught. On Linux each worker asks the kernel, in its initializer, to
  send it SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon
  thread in the worker also polls its parent pid and exits once it has changed.

Workers are spawned (no forked copies of the parent's solver or BLAS threads, the same on
every OS); each keeps the solver's per-process cache of compiled subproblems for its life.
"""

from __future__ import annotations

import contextlib
import ctypes
import itertools
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

import numpy as np

from baselines.ocp.slew_table.grid import SlewInstance

__all__ = ["PARENT_POLL_S", "RunInterrupted", "handle_termination", "solve_chunk",
           "solved_chunks"]

#: Period of a worker's check that its parent is still alive [s].
PARENT_POLL_S = 0.5
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

SolveFn = Callable[..., object]
_MISSING = object()


class RunInterrupted(KeyboardInterrupt):
    """The run was stopped by SIGINT or SIGTERM (``signum``); finished rows are on disk."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def handle_termination():
    """Turn SIGINT and SIGTERM into ``RunInterrupted`` for the duration of the block (main
    thread only; elsewhere the block runs unchanged)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def raise_interrupted(signum, frame):
        for other in (signal.SIGINT, signal.SIGTERM):  # a second signal must not cut the
            signal.signal(other, signal.SIG_IGN)       # clean-up short; restored below
        raise RunInterrupted(signum)

    previous = {s: signal.signal(s, raise_interrupted) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _watch_parent(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(PARENT_POLL_S)


def _worker_init(parent_pid: int) -> None:
    """Worker initializer: ignore SIGINT, die with the parent (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="watch-parent").start()


def _result_field(result, name: str, default=_MISSING):
    value = result.get(name, default) if isinstance(result, Mapping) else getattr(
        result, name, default)
    if value is _MISSING:
        raise AttributeError(f"solve result has no {name!r}")
    return value


def _one_line(text: str) -> str:
    # One CSV record per physical line keeps truncated-file recovery to "drop the last line".
    return " ".join(str(text).split())


def _row(instance: SlewInstance, **values) -> dict:
    x, y, z = instance.axis
    return {"instance_id": instance.instance_id, "axis_x": x, "axis_y": y, "axis_z": z,
            "angle_deg": instance.angle_deg, **values}


def solve_chunk(solve: SolveFn, chunk: Sequence[SlewInstance], nodes: int) -> list[dict]:
    """Solve each instance; an exception becomes an unconverged "error: ..." row."""
    rows = []
    for instance in chunk:
        start = time.perf_counter()
        try:
            result = solve(np.array(instance.axis), instance.angle_deg, nodes=nodes)
            elapsed = time.perf_counter() - start
            solve_time = _result_field(result, "solve_time_s", None)
            rows.append(_row(
                instance,
                final_time_s=float(_result_field(result, "final_time_s")),
                energy_J=float(_result_field(result, "energy_J")),
                converged=bool(_result_field(result, "converged")),
                status=_one_line(_result_field(result, "status", "")),
                iterations=int(_result_field(result, "iterations")),
                solve_time_s=float(elapsed if solve_time is None else solve_time),
            ))
        except Exception as exc:  # one bad instance must not end an 8800-instance run
            rows.append(_row(
                instance, final_time_s=math.nan, energy_J=math.nan, converged=False,
                status=_one_line(f"error: {type(exc).__name__}: {exc}"), iterations=0,
                solve_time_s=time.perf_counter() - start,
            ))
    return rows


def _stop(executor: ProcessPoolExecutor) -> None:
    """Cancel queued work and terminate the workers now (``shutdown`` drops its list of
    processes, so it is taken first)."""
    processes = list((getattr(executor, "_processes", None) or {}).values())
    terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        with contextlib.suppress(Exception):
            terminate()
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(timeout=5.0)
            if process.is_alive():
                process.kill()
                process.join(timeout=5.0)


def solved_chunks(instances: Sequence[SlewInstance], *, workers: int, nodes: int,
                  solve: SolveFn, chunk_size: int, runner=None):
    """Yield lists of rows chunk by chunk, in the order of ``instances`` whatever the order
    in which the chunks finish; at most 2 chunks per worker are in flight.

    With ``runner`` (a ``baselines.common.backend.RayRunner``) each chunk is a Ray task;
    otherwise ``workers`` <= 1 solves the instances in this process and more spawn a process
    pool. On any exception (``RunInterrupted`` included) and on early close, queued work is
    cancelled and the workers are terminated before the exception propagates.
    """
    chunks = [instances[i:i + chunk_size] for i in range(0, len(instances), chunk_size)]
    if runner is not None:
        yield from runner.imap(solve_chunk, ((solve, chunk, nodes) for chunk in chunks))
        return
    workers = min(workers, len(chunks))
    if workers <= 1:
        for chunk in chunks:
            yield solve_chunk(solve, chunk, nodes)
        return
    executor = ProcessPoolExecutor(max_workers=workers,
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_init, initargs=(os.getpid(),))
    queue = enumerate(chunks)
    finished = False
    next_index, done = 0, {}  # chunks finished out of order wait here for their turn
    index_of = {}

    def submit(item):
        future = executor.submit(solve_chunk, solve, item[1], nodes)
        index_of[future] = item[0]
        return future

    try:
        pending = {submit(item) for item in itertools.islice(queue, 2 * workers)}
        while pending:
            finished_now, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished_now:
                done[index_of.pop(future)] = future.result()
                item = next(queue, None)
                if item is not None:
                    pending.add(submit(item))
            while next_index in done:
                yield done.pop(next_index)
                next_index += 1
        finished = True
    finally:
        if finished:
            executor.shutdown(wait=True)
        else:
            _stop(executor)
