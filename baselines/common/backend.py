"""Where the units of work of a command run: the local process pool or a Ray cluster.

``sc-baselines slew-table`` (one unit: a slew instance), ``evaluate`` and ``bench`` (one
unit: an episode) take ``--backend local|ray`` and ``--address ADDR``:

* ``local`` (the default): the command's own process pool (``--workers`` / ``--jobs``);
* ``ray`` without ``--address``: a Ray instance started in this process with as many CPUs as
  ``--workers`` / ``--jobs``, stopped at the end;
* ``ray --address auto | host:port | ray://host:port``: a running cluster (``ray start
  --head`` and ``ray start --address``); every node needs this package installed.

Ray gets one task per unit, each declaring its CPU (``num_cpus``) and retried by Ray when its
worker process dies (``max_retries``); results come back in task order whatever the order of
completion, so the rows and files are those of the local backend. Ray is imported here only
when the backend is ``ray`` (``pip install "sc-envs[ray]"``), so the core package does not need
it. A process that is already connected to Ray (``ray.init`` called by a Python user or a
test) is reused and left connected.

Provenance (``backend_info``): ``{"name", "address", "nodes", "cpus"}``, written into
evaluate's ``config.json`` and the slew table's sidecar.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import re
import socket
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass

from baselines.common.errors import UsageError, one_line

__all__ = ["BACKENDS", "MAX_RETRIES", "RAY_EXTRA", "BackendChoice", "RayRunner", "WorkerLost",
           "add_backend_arguments", "backend_choice", "local_info", "open_backend"]

BACKENDS = ("local", "ray")
#: How often Ray reruns a task whose worker process died (a raised exception is not retried).
MAX_RETRIES = 3
#: The extra that installs Ray.
RAY_EXTRA = 'pip install "sc-envs[ray]"'
#: How long the reachability check of ``host:port`` waits [s].
CONNECT_TIMEOUT_S = 5.0
_HOST_PORT = re.compile(r"^(?:ray://)?(\[[0-9a-fA-F:]+\]|[^:/\s]+):(\d{1,5})$")


class WorkerLost(RuntimeError):
    """A unit of work failed on Ray after its retries (its worker or node kept dying)."""


@dataclass(frozen=True)
class BackendChoice:
    """A validated ``--backend`` / ``--address`` pair (address None: a fresh local Ray)."""

    name: str = "local"
    address: str | None = None

    def __post_init__(self) -> None:
        if self.name not in BACKENDS:
            raise UsageError(f"--backend must be one of {', '.join(BACKENDS)}, got "
                             f"{self.name!r}")
        if self.address is not None and self.name != "ray":
            raise UsageError("--address needs --backend ray")


def add_backend_arguments(parser: argparse.ArgumentParser, unit: str) -> None:
    """``--backend local|ray`` and ``--address ADDR``; ``unit`` names one task ("episode")."""
    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help=f"where the work runs: local process pool (default) or Ray, one "
                        f"task per {unit}")
    parser.add_argument("--address", default=None, metavar="ADDR",
                        help="Ray cluster to use with --backend ray: auto, host:port or "
                        "ray://host:port (default: start a local Ray)")


def _check_reachable(address: str) -> None:
    match = _HOST_PORT.match(address)
    if match is None:
        raise UsageError(f"--address must be auto, host:port or ray://host:port, got "
                         f"{address!r}")
    host, port = match.group(1).strip("[]"), int(match.group(2))
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise UsageError(f"--address {address}: no Ray cluster reachable there "
                         f"({one_line(exc)})") from None


def backend_choice(name: str = "local", address: str | None = None) -> BackendChoice:
    """Check ``--backend`` / ``--address`` before any work (``UsageError``, one line): the
    address needs ``ray``, ``ray`` needs the ``ray`` extra, and a ``host:port`` or ``ray://``
    address must accept a connection."""
    choice = BackendChoice(name, address)
    if choice.name == "ray":
        if importlib.util.find_spec("ray") is None:
            raise UsageError(f"--backend ray needs Ray, which is not installed: {RAY_EXTRA}")
        if address is not None and address != "auto":
            _check_reachable(address)
    return choice


def local_info(workers: int) -> dict:
    """The provenance record of the local process pool with ``workers`` processes."""
    return {"name": "local", "address": None, "nodes": 1, "cpus": int(workers)}


class RayRunner:
    """A connected Ray: ``imap`` runs tasks in order, ``info`` says where."""

    def __init__(self, ray, address: str | None) -> None:
        self._ray = ray
        self.address = address

    def info(self) -> dict:
        """``{"name": "ray", "address", "nodes": alive nodes, "cpus": cluster CPUs}``."""
        ray = self._ray
        nodes = sum(1 for node in ray.nodes() if node.get("Alive"))
        cpus = ray.cluster_resources().get("CPU", 0)
        return {"name": "ray", "address": self.address, "nodes": nodes,
                "cpus": int(cpus) if float(cpus).is_integer() else float(cpus)}

    def imap(self, fn: Callable, tasks: Iterable[tuple], *, num_cpus: float = 1.0,
             window: int | None = None) -> Iterator:
        """``fn(*task)`` for each task as a Ray task (``num_cpus`` each, retried
        ``MAX_RETRIES`` times if its worker dies), yielded in task order; at most ``window``
        tasks (default twice the cluster's CPUs) are submitted and not yet yielded. On any
        exception or early close the tasks not yet yielded are cancelled."""
        ray = self._ray
        remote = ray.remote(fn).options(num_cpus=num_cpus, max_retries=MAX_RETRIES,
                                        retry_exceptions=False)
        if window is None:
            window = max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
        tasks = iter(tasks)
        pending: dict = {}   # ObjectRef -> index
        done: dict = {}      # index -> result
        submitted = yielded = 0
        try:
            while True:
                while submitted - yielded < window:
                    task = next(tasks, None)
                    if task is None:
                        break
                    pending[remote.remote(*task)] = submitted
                    submitted += 1
                if yielded in done:
                    yield done.pop(yielded)
                    yielded += 1
                    continue
                if not pending:
                    return
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    try:
                        done[pending.pop(ref)] = ray.get(ref)
                    except ray.exceptions.RayTaskError:
                        raise  # the function raised: its own exception, not a lost worker
                    except ray.exceptions.RayError as exc:
                        raise WorkerLost(f"a Ray task failed after {MAX_RETRIES} retries "
                                         f"({one_line(exc, 300)})") from None
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)


@contextlib.contextmanager
def open_backend(choice: BackendChoice | None, cpus: int = 1):
    """Yield None for the local backend, a connected ``RayRunner`` for Ray.

    Without an address a local Ray with ``cpus`` CPUs is started, and stopped at the end;
    a process already connected to Ray is reused and stays connected.

    Raises:
        UsageError: Ray missing, or the cluster refused the connection (one line).
    """
    if choice is None or choice.name == "local":
        yield None
        return
    if importlib.util.find_spec("ray") is None:
        raise UsageError(f"--backend ray needs Ray, which is not installed: {RAY_EXTRA}")
    import ray

    started = not ray.is_initialized()
    if started:
        options = {"address": choice.address} if choice.address else {
            "address": "local", "num_cpus": int(cpus),  # a new Ray, whatever RAY_ADDRESS says
            # Ray starts its workers at niceness 15; the local pool it stands in for runs at 0
            "_system_config": {"worker_niceness": 0}}
        try:
            ray.init(**options, include_dashboard=False, log_to_driver=False,
                     logging_level="warning")
        except (ConnectionError, RuntimeError, ValueError) as exc:
            where = f"--address {choice.address}" if choice.address else "--backend ray"
            raise UsageError(f"{where}: {one_line(exc, 300)}") from None
    try:
        address = choice.address  # as given; the cluster's own address if "auto" or reused
        if not started or address in (None, "auto"):
            address = getattr(ray.get_runtime_context(), "gcs_address", None) or address
        yield RayRunner(ray, address)
    finally:
        if started:
            ray.shutdown()
