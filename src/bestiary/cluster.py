"""Evaluation on a Ray cluster (paper §7.3 farmed fitness tests out to 32 processors).

`RayEvaluator` is one more `compute.Evaluator`: evolution hands it a batch of jobs and gets
their results back in job order, so a run evaluated on Ray is bit for bit the run the serial
evaluator and the process pool give (tested). Ray is an optional extra (`pip install
'bestiary[ray]'`) imported only when a `RayEvaluator` is made; nothing else needs it.

How a batch runs. The batch's jobs are put in Ray's object store once (`ray.put`: a genome or
configuration shared by many jobs, such as an all-vs-best opponent, is serialized once), and
the batch is cut into chunks, several jobs per Ray task so scheduling stays small beside a
contest. Chunks shrink towards the end of the batch (guided scheduling: about a
`1 / (2 * CPUs)` share of what is left, at most `CHUNK_MOST`) so the last tasks of a
generation are short. Each worker reads a batch from the object store once and keeps it while
the batch lasts. Ray tasks, not actors: a task can be cancelled, and one lost with its node is
simply run again elsewhere.

Faults, as in the process pool. A chunk whose worker dies (a fatal error in native code, the
kernel's OOM killer) is run again one job per task; a job whose worker dies again gets
`compute.crashed(job)`: zero fitness, "crashed the simulator". A job lost with its node is run
again without counting against it. A Python exception raised by a job is raised here, as the
process pool does. Ctrl-C (or any exception) cancels what is still queued or running.

The straggler rule by wall clock (opt-in, `ClusterConfig.straggler_seconds`): the paper cut
the slowest few fitness tests of a generation so that processors would not wait for them.
Here, once a batch of contests has run that many seconds, every chunk still unfinished is
cancelled (`ray.cancel`, force) and its contests come back as cut (`ended == "cut"`, zero
fitness for the sides that count). Which contests that cuts depends on the machines' speed and
load, so such a run is not reproducible and run.db says so (`evolution.run`, `status`). The
default stays the deterministic cost cut (`compute.stragglers`); viability checks are never cut.

Versions. A node with another Ray, Python, Bestiary, MuJoCo, numba or numpy, or another
physics version, would give other results silently: each node is asked its versions (by a
small task pinned to it) when the evaluator connects and whenever new nodes join, and a
mismatch is a one-line `ClusterError` saying which node differs and how.

Security: a Ray cluster runs whatever anyone who reaches its ports sends it. A local Ray started
by this module (address "local") listens on the loopback interface only; a cluster started with
`ray start` must be bound to a private interface (README, "Running across several machines").
"""

from __future__ import annotations

import math
import os
import platform
import re
import socket
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from bestiary import checks, versions
from bestiary.checks import bounded
from bestiary.compute import Check, Evaluator, JobFunction, ProgressCallback, Result, crashed, perform

CHUNK_MOST = 8  # jobs per Ray task at most: a contest is ~0.1-1 s, a Ray task ~1-2 ms of overhead
LOCAL, AUTO = "local", "auto"
_ADDRESS = re.compile(r"^(?:\[(?P<ip6>[0-9A-Fa-f:.]+)\]|(?P<host>[A-Za-z0-9.-]+)):(?P<port>[0-9]{1,5})$")
_CONNECT_SECONDS = 5.0


class ClusterError(ValueError):
    """Ray is missing, unreachable, or its nodes run other versions; the message is one line."""


@dataclass(frozen=True)
class ClusterConfig:
    """Where a run's contests go when not to the local process pool: a Ray cluster.

    address: "local" starts a Ray of this machine's CPUs for the run, on the loopback interface;
        "auto" joins the cluster `ray start` runs on this machine; "HOST:PORT" is a cluster's
        head (the address `ray start --head` prints). Changes speed only, never results.
    straggler_seconds: None (default) keeps the deterministic cost cut only; a number turns on
        the paper's wall-clock rule: contests still unfinished that many seconds into a batch
        are cancelled and cut. Results then depend on timing: the run is marked not reproducible.
    """

    address: str = LOCAL
    straggler_seconds: float | None = bounded(None, 0.0, 86400.0, open_low=True, optional=True)

    def __post_init__(self) -> None:
        checks.enforce(self, [] if isinstance(self.address, str) and _valid_address(self.address) else [
            ("address", f"{self.address!r} is not local, auto or HOST:PORT (port in [1, 65535])")])


def _valid_address(address: str) -> bool:
    if address in (LOCAL, AUTO):
        return True
    m = _ADDRESS.match(address)
    return m is not None and 1 <= int(m["port"]) <= 65535


def _host_port(address: str) -> tuple[str, int]:
    m = _ADDRESS.match(address)
    assert m is not None, address
    return (m["ip6"] or m["host"], int(m["port"]))


def evaluator_for(config: Any, function: JobFunction = perform) -> Evaluator:
    """The evaluator a run's configuration (a RunConfig) asks for: Ray when `config.cluster` is set, else the
    local process pool of `config.workers`."""
    from bestiary.compute import make_evaluator

    if getattr(config, "cluster", None) is None:
        return make_evaluator(config.workers, function)
    return RayEvaluator(config.cluster.address, function, config.cluster.straggler_seconds)


def import_ray() -> Any:
    """The `ray` module, or a one-line ClusterError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ClusterError("--evaluator ray: Ray is not installed; install it with "
                           "pip install 'bestiary[ray]' (on every node of the cluster)") from None
    return ray


def node_environment() -> dict[str, str]:
    """What must be equal on every node and the driver: Python, Ray, and `versions.environment()`."""
    import ray

    return {"python": platform.python_version(), "ray": ray.__version__, **versions.environment()}


# --- the worker side: plain module functions, so Ray pickles them by reference ---

_BATCH: dict[str, Sequence[Any]] = {}  # the batch this worker is serving: object id -> jobs


def _run_chunk(function: JobFunction, batch: list[Any], indices: Sequence[int]) -> list[Result]:
    """Run jobs `indices` of the batch held in the object store (`batch[0]`, a reference passed
    in a list so that this worker fetches and keeps it, once per batch)."""
    import ray

    key = batch[0].hex()
    if key not in _BATCH:
        _BATCH.clear()
        _BATCH[key] = ray.get(batch[0])
    jobs = _BATCH[key]
    return [function(jobs[i]) for i in indices]


def chunks(count: int, cpus: int, most: int = CHUNK_MOST) -> list[range]:
    """Guided chunks of `range(count)`: each about a 1/(2 cpus) share of what is left, between 1
    and `most` jobs, so the batch's last Ray tasks are single jobs."""
    out, start = [], 0
    while start < count:
        size = max(1, min(most, math.ceil((count - start) / (2 * max(1, cpus)))))
        out.append(range(start, min(count, start + size)))
        start += size
    return out


def cut(job: Any) -> Result:
    """The result of a contest cancelled by the wall-clock straggler rule: cut, no fitness."""
    from bestiary.contest import ContestResult, Ended
    from bestiary.tasks import DEFAULT as DEFAULT_TASK

    return ContestResult(fitness=(0.0, 0.0), distance=(math.inf, math.inf), disqualified=(None, None),
                         sim_time=0.0, steps=0, ended=Ended.CUT, cost=0, solo=job.b is None,
                         task=getattr(job.config, "task", DEFAULT_TASK))


# --- the driver side ---


class RayEvaluator:
    """Runs jobs as Ray tasks on a cluster (see the module docstring); results in job order.

    `address` as in ClusterConfig. If this process is already connected to Ray (`ray.init`
    was called), that connection is used and left open by `close`; otherwise the evaluator
    connects (or starts a local Ray) and `close` disconnects. `check_versions=False` skips the
    version check (for experiments only).
    """

    def __init__(self, address: str = LOCAL, function: JobFunction = perform,
                 straggler_seconds: float | None = None, *, chunk_most: int = CHUNK_MOST,
                 check_versions: bool = True) -> None:
        try:
            ClusterConfig(address, straggler_seconds)
        except checks.Invalid as e:
            raise ClusterError(str(e)) from None
        self.address, self.function, self.straggler_seconds = address, function, straggler_seconds
        self.chunk_most = chunk_most
        if address not in (LOCAL, AUTO):
            reachable(address)
        if address == LOCAL and "ray" not in sys.modules:
            # A Ray for this run alone listens on the loopback interface, never on the network.
            os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        self._ray = import_ray()
        self._owned = _connect(self._ray, address)
        self._remote = self._ray.remote(_run_chunk)
        self._checked: set[str] = set()
        self._check = check_versions
        try:
            self._check_nodes()
        except BaseException:
            self.close()
            raise

    @property
    def not_reproducible(self) -> str | None:
        """Why runs evaluated here are not reproducible (the wall-clock rule), or None."""
        if self.straggler_seconds is None:
            return None
        return (f"the wall-clock straggler rule (contests unfinished {self.straggler_seconds:g} s "
                "into a batch cancelled and cut, on Ray)")

    def cpus(self) -> int:
        """The cluster's CPUs now."""
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def evaluate(self, tasks: Sequence[Any], progress: ProgressCallback | None = None) -> list[Result]:
        """Results of `tasks` in order; `progress(done, total)` after each finished Ray task."""
        if self._ray is None:
            raise RuntimeError("RayEvaluator is closed")
        ray = self._ray
        if not tasks:
            return []
        self._check_nodes()
        jobs = list(tasks)
        batch = [ray.put(jobs)]  # in a list: Ray passes the reference itself, not the jobs
        results: list[Result] = [None] * len(jobs)
        done = 0
        deadline = None
        if self.straggler_seconds is not None and not any(isinstance(j, Check) for j in jobs):
            deadline = time.monotonic() + self.straggler_seconds
        alone = self._remote.options(max_retries=0)
        pending: dict[Any, tuple[range | list[int], int]] = {}  # ref -> (indices, crashes so far)
        indices: range | list[int]
        for indices in chunks(len(jobs), self.cpus(), self.chunk_most):
            pending[alone.remote(self.function, batch, list(indices))] = (indices, 0)

        def finish(i: int, result: Result) -> None:
            nonlocal done
            results[i] = result
            done += 1
            if progress is not None:
                progress(done, len(jobs))

        try:
            while pending:
                timeout = None if deadline is None else max(0.0, deadline - time.monotonic())
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=timeout)
                if not ready:  # the wall-clock budget is spent: cut what is left
                    for ref in pending:
                        ray.cancel(ref, force=True)
                    for indices, _ in pending.values():
                        for i in indices:
                            finish(i, cut(jobs[i]))
                    pending.clear()
                    break
                for ref in ready:
                    indices, crashes = pending.pop(ref)
                    try:
                        values = ray.get(ref)
                    except (ray.exceptions.NodeDiedError, ray.exceptions.LocalRayletDiedError,
                            ray.exceptions.ObjectLostError, ray.exceptions.OwnerDiedError):
                        # lost with its node: run again elsewhere, not the jobs' fault
                        pending[alone.remote(self.function, batch, list(indices))] = (indices, crashes)
                        continue
                    except (ray.exceptions.WorkerCrashedError, ray.exceptions.OutOfMemoryError):
                        if len(indices) == 1 and crashes >= 1:  # alone, and dead again: the culprit
                            finish(indices[0], crashed(jobs[indices[0]]))
                        else:  # find the culprit: every job of the chunk again, alone
                            for i in indices:
                                pending[alone.remote(self.function, batch, [i])] = ([i], crashes + 1)
                        continue
                    for i, value in zip(indices, values):
                        finish(i, value)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        finally:
            del batch
        return results

    def close(self) -> None:
        """Disconnect from Ray (shutting down a local Ray this evaluator started)."""
        if self._ray is not None and self._owned:
            self._ray.shutdown()
        self._ray = None

    def __enter__(self) -> RayEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_nodes(self) -> None:
        """Ask every new node with CPUs its versions; a ClusterError naming the first that differs."""
        if not self._check:
            return
        ray = self._ray
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        new = [n for n in ray.nodes() if n.get("Alive") and n.get("Resources", {}).get("CPU", 0) > 0
               and n["NodeID"] not in self._checked]
        if not new:
            return
        probe = ray.remote(node_environment)
        refs = [probe.options(num_cpus=0, max_retries=0, scheduling_strategy=NodeAffinitySchedulingStrategy(
            n["NodeID"], soft=False)).remote() for n in new]
        here = node_environment()
        for node, theirs in zip(new, ray.get(refs)):
            differs = versions.differences(dict(here), theirs)
            if differs:
                raise ClusterError(f"the Ray cluster's node {node.get('NodeManagerAddress', node['NodeID'])} runs "
                                   f"other versions than this machine (here -> there: {', '.join(differs)}); install the same "
                                   "Python, Ray, Bestiary and MuJoCo on every node (results would silently differ)")
            self._checked.add(node["NodeID"])


# The start of an HTTP/2 connection (RFC 9113 §3.4): the client preface and an empty SETTINGS frame.
_HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])


def reachable(address: str) -> None:
    """A ClusterError, within _CONNECT_SECONDS, unless a gRPC server (as Ray's GCS is) answers at
    HOST:PORT: for anything else ray.init would wait about half a minute, printing Ray's own errors."""
    host, port = _host_port(address)
    try:
        with socket.create_connection((host, port), timeout=_CONNECT_SECONDS) as connection:
            connection.sendall(_HTTP2_PREFACE)
            answer = connection.recv(9)  # a server speaking HTTP/2 sends its SETTINGS frame first
    except TimeoutError:
        answer = None
    except OSError as e:
        reason = e.strerror or type(e).__name__
        raise ClusterError(f"--address {address}: cannot reach a Ray cluster there ({reason.lower()}); "
                           "start one with `ray start --head` or check the address") from None
    if answer is None or len(answer) < 4 or answer[3] != 4:
        said = f"nothing in {_CONNECT_SECONDS:g} s" if answer is None else "not as Ray's GCS (gRPC) does"
        raise ClusterError(f"--address {address}: something listens there but answers {said}: not a Ray "
                           "cluster's address (`ray start --head` prints it)")


def _connect(ray: Any, address: str) -> bool:
    """Connect this process to Ray; True if it started or joined it (and so must shut it down)."""
    if ray.is_initialized():
        return False
    options: dict[str, Any] = {"logging_level": "ERROR", "log_to_driver": False, "configure_logging": True}
    try:
        if address == LOCAL:
            ray.init(include_dashboard=False, _node_ip_address="127.0.0.1", **options)
        else:
            ray.init(address=address, **options)
    except (ConnectionError, RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ClusterError(f"--address {address}: cannot connect to Ray ({first})") from None
    return True
