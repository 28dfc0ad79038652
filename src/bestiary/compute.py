"""Where fitness tests run (paper §7.3): the Evaluator protocol and its local implementations.

Evolution hands an evaluator a list of jobs (`Job`; named so apart from bestiary.tasks, the
kinds of trial), plain picklable data, and gets the results back in job order. It never learns
where or in which order they ran, so a run's results do not depend on the evaluator or the
number of workers. Two kinds of job exist:

- `Check`: is this genome viable, and how many parts does it grow (`Checked`)?
- `Match`: a trial of the configured task (`ContestConfig.task`): a contest between two
  genomes, or a solo trial when `b` is None (`ContestResult`).

A genome's preparation (repel and relaxation, `contest.prepare`) is kept per process, in
`PREPARATIONS` (the one cache of preparations, read and filled by `perform`); a Check's result
also carries it as plain data (`Checked.pose`), and `CachingEvaluator` sends it along with the
genome's later Matches (`Match.poses`), so whichever worker plays a contest takes the
preparation over (`contest.Prepared.from_pose`) instead of relaxing the genome again. Poses never
change a result (preparation is deterministic) and take no part in a job's equality.

An evaluator is built around one *job function* mapping a job to its result; the default,
`perform`, calls the contest module. Tests and experiments pass their own top-level (so
picklable) function instead.

`SerialEvaluator` runs tasks in this process. `ProcessEvaluator` keeps one
`ProcessPoolExecutor` for the whole run; if a task kills its worker process (a fatal error in
native code), the pool is rebuilt and the unfinished tasks are rerun one per fresh process, so
the culprit is found and given `crashed(task)` — zero fitness and a reason — instead of
crashing the run. A cluster evaluator (Ray) fits the same protocol:
`evaluate(tasks, progress) -> results in task order` and `close()`.

The straggler cut-off (§7.3) is decided on results, not on wall time: `stragglers` ranks a
generation's contests by their deterministic `cost` and names the slowest fraction.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Protocol

from bestiary.genome.model import Genome

if TYPE_CHECKING:
    from bestiary.contest import ContestConfig, Pose, Prepared


@dataclass(frozen=True)
class Check:
    """A job: the viability of one genome under a contest configuration (its task's scene)."""

    genome: Genome
    config: ContestConfig


@dataclass(frozen=True)
class Checked:
    """Result of a Check: None if viable, else the reason; the number of parts grown; and the
    genome's preparation (None from job functions that do not prepare)."""

    reason: str | None
    parts: int
    pose: Pose | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Match:
    """A job: a contest of `a` against `b`, or a solo trial of `a` when `b` is None, of the
    task `config.task`. `poses`: the sides' preparations where known (see the module docstring)."""

    a: Genome
    b: Genome | None
    config: ContestConfig
    poses: tuple[Pose | None, Pose | None] = field(default=(None, None), compare=False, repr=False)


Job = Check | Match
Result = Any  # Checked for a Check, ContestResult for a Match
JobFunction = Callable[[Job], Result]
ProgressCallback = Callable[[int, int], None]  # (tasks done, tasks in the batch)


class Preparations:
    """This process's preparations (`contest.Prepared`), by genome and preparation configuration:
    the `capacity` most recently used (a generation's one-to-beat is the usual hit). A
    preparation is a function of its key, so keeping it never changes a result."""

    def __init__(self, capacity: int = 4096) -> None:
        self.capacity = capacity
        self._kept: OrderedDict[tuple[Genome, ContestConfig], Prepared] = OrderedDict()

    def get(self, genome: Genome, config: ContestConfig, pose: Pose | None = None) -> Prepared:
        """The preparation of `genome` under `config`: kept, else taken over from `pose` (made by
        another process), else prepared now; kept either way."""
        from bestiary import contest

        key = (genome, contest.preparation_config(config))
        found = self._kept.get(key)
        if found is None:
            found = contest.Prepared.from_pose(genome, pose) if pose is not None else contest.prepare(genome, config)
            self._kept[key] = found
            while len(self._kept) > self.capacity:
                self._kept.popitem(last=False)
        else:
            self._kept.move_to_end(key)
        return found

    def clear(self) -> None:
        """Forget every preparation (as a fresh worker process)."""
        self._kept.clear()


PREPARATIONS = Preparations()  # this process's: every worker has its own


def perform(task: Job) -> Result:
    """The default task function: the real viability check and trial, preparing each genome once
    per process (`PREPARATIONS`)."""
    from bestiary import contest
    from bestiary.contest import Ended
    from bestiary.develop import grow

    if isinstance(task, Check):
        ready = PREPARATIONS.get(task.genome, task.config)
        reason = ready.reason if ready.ended is Ended.NOT_VIABLE else None  # as contest.viability
        parts = len((ready.phenotype.body if ready.phenotype is not None else grow(task.genome)).parts)
        return Checked(reason, parts, ready.pose)
    a = PREPARATIONS.get(task.a, task.config, task.poses[0])
    b = None if task.b is None else PREPARATIONS.get(task.b, task.config, task.poses[1])
    return contest.play(a, b, task.config)


CRASHED = "crashed the simulator (its worker process died)"


def crashed(task: Job) -> Result:
    """The result of a task whose process died: not viable, or a contest both sides lose."""
    if isinstance(task, Check):
        return Checked(CRASHED, 0)
    from bestiary.contest import ContestResult, Ended
    from bestiary.tasks import DEFAULT as DEFAULT_TASK

    return ContestResult(fitness=(0.0, 0.0), distance=(math.inf, math.inf),
                         disqualified=(CRASHED, None if task.b is None else CRASHED),
                         sim_time=0.0, steps=0, ended=Ended.DISQUALIFIED, cost=0, solo=task.b is None,
                         task=getattr(task.config, "task", DEFAULT_TASK))


class Evaluator(Protocol):
    """Runs tasks somewhere and returns their results in task order."""

    def evaluate(self, tasks: Sequence[Job], progress: ProgressCallback | None = None) -> list[Result]:
        """Results of `tasks`, in order; `progress(done, total)` after each finished task."""
        ...

    def close(self) -> None:
        """Release workers; the evaluator is unusable afterwards."""
        ...


class SerialEvaluator:
    """Runs every task in the calling process, one after another."""

    def __init__(self, function: JobFunction = perform) -> None:
        self.function = function

    def evaluate(self, tasks: Sequence[Job], progress: ProgressCallback | None = None) -> list[Result]:
        results = []
        for task in tasks:
            results.append(self.function(task))
            if progress is not None:
                progress(len(results), len(tasks))
        return results

    def close(self) -> None:
        pass

    def __enter__(self) -> SerialEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def default_start_method() -> str:
    """"forkserver" where the platform has it, else "spawn"; never "fork".

    Forking a process that already runs threads (numba's and MuJoCo's thread pools, rich's
    refresh thread) can copy held locks into the child and deadlock it. A forkserver forks
    workers from a small clean server process instead; "spawn" is the portable fallback.
    """
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


def _init_worker(path: list[str]) -> None:
    # Workers see the parent's import path, so task functions defined in modules the parent
    # imported from outside the installed packages (tests, scripts) unpickle in the worker.
    sys.path[:] = path
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_end_with, args=(parent,), name="bestiary-end-with-driver", daemon=True).start()


def _end_with(parent: Any) -> None:
    """End this worker as soon as the process that made the pool ends, however it ends (SIGTERM,
    SIGKILL, a crash): the pool's queues alone would keep the worker waiting for ever, holding
    its memory. `parent.join()` waits on the pipe the driver holds open while it lives."""
    parent.join()
    os._exit(1)


def _context(start_method: str, function: JobFunction) -> multiprocessing.context.BaseContext:
    """The multiprocessing context of a pool: for "forkserver", one whose workers never run
    the caller's `__main__`.

    Stock "forkserver" and "spawn" re-run the main script in every worker (as `__mp_main__`),
    so that functions defined there unpickle; a script that calls `bestiary.evolve` without an
    `if __name__ == "__main__":` guard then starts the run again in each worker, which fails
    and is restarted forever. Bestiary's tasks and task functions live in importable modules,
    so its workers skip `__main__`. A task function defined in `__main__` itself keeps the
    stock behaviour (its script needs the guard), as does "spawn" (platforms without fork).
    """
    if start_method != "forkserver" or getattr(function, "__module__", None) == "__main__":
        return multiprocessing.get_context(start_method)
    return _MAIN_FREE_FORKSERVER


if sys.platform != "win32":  # the platforms with a fork server
    import io
    from multiprocessing import context as _mp_context
    from multiprocessing import forkserver as _forkserver
    from multiprocessing import popen_forkserver as _popen_forkserver
    from multiprocessing import reduction as _reduction
    from multiprocessing import spawn as _spawn
    from multiprocessing import util as _util

    # Bestiary's own fork server, preloading nothing: the process-wide one (whose preload list
    # includes `__main__` by default) stays as the caller left it.
    _SERVER = _forkserver.ForkServer()
    _SERVER.set_forkserver_preload([])

    class _MainFreePopen(_popen_forkserver.Popen):
        """Starts a worker from `_SERVER` without telling it the parent's main module.

        CPython passes each new worker "preparation data" that names `__main__` by path or
        module name, and `multiprocessing.spawn.prepare` runs it there. The only change from
        `popen_forkserver.Popen._launch` (CPython 3.11-3.13) is leaving those two entries out
        and asking `_SERVER` for the process.
        """

        def _launch(self, process_obj: Any) -> None:
            prep_data = _spawn.get_preparation_data(process_obj._name)
            prep_data.pop("init_main_from_path", None)
            prep_data.pop("init_main_from_name", None)
            buf = io.BytesIO()
            _mp_context.set_spawning_popen(self)
            try:
                _reduction.dump(prep_data, buf)
                _reduction.dump(process_obj, buf)
            finally:
                _mp_context.set_spawning_popen(None)
            self.sentinel, w = _SERVER.connect_to_new_process(self._fds)  # type: ignore[attr-defined]
            parent_w = os.dup(w)  # the child watches this end to notice its parent's death
            self.finalizer = _util.Finalize(self, _util.close_fds, (parent_w, self.sentinel))  # type: ignore[attr-defined]
            with open(w, "wb", closefd=True) as f:
                f.write(buf.getbuffer())
            self.pid = _forkserver.read_signed(self.sentinel)

    class _MainFreeProcess(_mp_context.ForkServerProcess):
        _start_method = "forkserver"

        @staticmethod
        def _Popen(process_obj: Any) -> _MainFreePopen:
            return _MainFreePopen(process_obj)

    class _MainFreeContext(_mp_context.ForkServerContext):
        Process = _MainFreeProcess

    _MAIN_FREE_FORKSERVER: multiprocessing.context.BaseContext = _MainFreeContext()


class ProcessEvaluator:
    """Runs tasks on a pool of local worker processes, created once and reused.

    `workers` defaults to os.cpu_count(). Results come back in task order whatever order the
    workers finish in.
    """

    def __init__(self, workers: int | None = None, function: JobFunction = perform,
                 start_method: str | None = None) -> None:
        self.function = function
        self.workers = workers if workers else (os.cpu_count() or 1)
        self.start_method = start_method or default_start_method()
        self._pool: ProcessPoolExecutor | None = self._new_pool(self.workers)

    def _new_pool(self, workers: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=workers, mp_context=_context(self.start_method, self.function),
                                   initializer=_init_worker, initargs=(list(sys.path),))

    def evaluate(self, tasks: Sequence[Job], progress: ProgressCallback | None = None) -> list[Result]:
        if self._pool is None:
            raise RuntimeError("ProcessEvaluator is closed")
        futures: dict[Future[Result], int] = {self._pool.submit(self.function, t): i
                                              for i, t in enumerate(tasks)}
        results: list[Result] = [None] * len(tasks)
        finished = [False] * len(tasks)
        pending = set(futures)
        broken = False

        def finish(i: int, result: Result) -> None:
            results[i], finished[i] = result, True
            if progress is not None:
                progress(sum(finished), len(tasks))

        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    try:
                        finish(futures[future], future.result())
                    except BrokenProcessPool:
                        broken = True
        except BaseException:
            for future in pending:
                future.cancel()
            raise
        if broken:  # a task killed its worker: find it, one task per fresh process
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = self._new_pool(self.workers)
            for i in (i for i, ok in enumerate(finished) if not ok):
                finish(i, self._isolated(tasks[i]))
        return results

    def _isolated(self, task: Job) -> Result:
        """`task` run alone in a new process: its result, or `crashed(task)` if it dies."""
        with self._new_pool(1) as pool:
            try:
                return pool.submit(self.function, task).result()
            except BrokenProcessPool:
                return crashed(task)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> ProcessEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def make_evaluator(workers: int, function: JobFunction = perform) -> ProcessEvaluator:
    """The evaluator of a run: a process pool of `workers` (0 = os.cpu_count()), even for one.

    Even one worker runs in its own process, so a task that kills its process (a fatal error
    in native code) costs that task, not the run. `SerialEvaluator` runs tasks in the calling
    process, for debugging and tests.
    """
    return ProcessEvaluator(workers, function)


class CachingEvaluator:
    """Another evaluator behind a cache of results by task (issue 7: caches never change results).

    A task is plain frozen data and its result a deterministic function of it, so a task seen
    before (a survivor meeting an unchanged one-to-beat again, a genome checked twice) is
    answered from the cache, and identical tasks within a batch run once. The `capacity` most
    recently used results are kept; `hits` counts the tasks answered without running.

    It also remembers the poses that Checks bring back, by genome and configuration (the
    `capacity` latest), and attaches them to the Matches it sends on (`Match.poses`).
    """

    def __init__(self, inner: Evaluator, capacity: int = 50_000) -> None:
        self.inner, self.capacity, self.hits = inner, capacity, 0
        self._results: OrderedDict[Job, Result] = OrderedDict()
        self._poses: OrderedDict[tuple[Genome, Any], Pose] = OrderedDict()

    def _posed(self, task: Job) -> Job:
        """`task` with the poses known for its genomes."""
        if not isinstance(task, Match):
            return task
        a, b = (None if g is None else self._poses.get((g, task.config)) for g in (task.a, task.b))
        return replace(task, poses=(a, b)) if a or b else task

    def _remember(self, task: Job, result: Result) -> None:
        pose = getattr(result, "pose", None)
        if isinstance(task, Check) and pose is not None:
            self._poses[(task.genome, task.config)] = pose
            while len(self._poses) > self.capacity:
                self._poses.popitem(last=False)

    def evaluate(self, tasks: Sequence[Job], progress: ProgressCallback | None = None) -> list[Result]:
        todo = list(dict.fromkeys(t for t in tasks if t not in self._results))
        known = len(tasks) - len(todo)
        self.hits += known

        def forward(done: int, total: int) -> None:
            if progress is not None:
                progress(known + done, len(tasks))

        for task, result in zip(todo, self.inner.evaluate([self._posed(t) for t in todo], forward) if todo else []):
            self._results[task] = result
            self._remember(task, result)
        results = []
        for t in tasks:
            self._results.move_to_end(t)
            results.append(self._results[t])
        while len(self._results) > self.capacity:
            self._results.popitem(last=False)
        if progress is not None and not todo:
            progress(len(tasks), len(tasks))
        return results

    def close(self) -> None:
        self.inner.close()


def stragglers(costs: Sequence[int], fraction: float) -> list[int]:
    """Indices of the slowest `floor(fraction * len(costs))` contests, slowest first.

    Ranked by deterministic cost, highest first; equal costs are broken by the later position
    first, so the choice is a pure function of the costs.
    """
    count = int(fraction * len(costs) + 1e-9)
    order = sorted(range(len(costs)), key=lambda i: (-costs[i], -i))
    return order[:count]
