"""Evaluators return results in task order whatever runs them; the straggler rule is a pure
function of costs."""

import os
import time
from pathlib import Path

import pytest

from bestiary.compute import (
    CRASHED,
    Check,
    Checked,
    Match,
    ProcessEvaluator,
    SerialEvaluator,
    crashed,
    default_start_method,
    make_evaluator,
    stragglers,
)
from bestiary.genome.model import Genome, Node

ROOT = str(Path(__file__).resolve().parents[1])


def box(size):
    return Genome((Node((size, 0.1, 0.1)),))


def slow_task(task):
    """A task function whose run time falls with the task number, so a pool finishes out of order."""
    if isinstance(task, Check):
        return Checked(None, round(task.genome.nodes[0].dimensions[0] * 100))
    size = task.a.nodes[0].dimensions[0]
    time.sleep(0.05 * (1.0 - size))
    return (size, task.b.nodes[0].dimensions[0] if task.b is not None else None)


TASKS = [Match(box(0.1 + 0.08 * i), box(0.9 - 0.08 * i) if i % 3 else None, None) for i in range(10)]


def test_serial_results_in_order_with_progress():
    calls = []
    results = SerialEvaluator(slow_task).evaluate(TASKS, lambda done, total: calls.append((done, total)))
    assert [r[0] for r in results] == pytest.approx([0.1 + 0.08 * i for i in range(10)])
    assert calls == [(i, 10) for i in range(1, 11)]


def test_process_pool_matches_serial_in_task_order(monkeypatch):
    monkeypatch.syspath_prepend(ROOT)  # so the workers import this module's task function
    calls = []
    with ProcessEvaluator(2, slow_task) as pool:
        results = pool.evaluate(TASKS + [Check(box(0.5), None)], lambda d, t: calls.append(d))
        again = pool.evaluate(TASKS[:3])  # the same pool serves several batches
    assert results == SerialEvaluator(slow_task).evaluate(TASKS + [Check(box(0.5), None)])
    assert results[-1] == Checked(None, 50)
    assert again == results[:3]
    assert calls == list(range(1, 12))


def crashing_task(task):
    """Kills its worker process for a box of size 0.5, like a fatal error in native code."""
    if task.a.nodes[0].dimensions[0] == 0.5:
        os._exit(3)
    return slow_task(task)


def test_a_task_that_kills_its_worker_gets_a_crash_result_and_the_rest_stand(monkeypatch):
    monkeypatch.syspath_prepend(ROOT)
    tasks = [Match(box(0.1 * i), box(0.2), None) for i in range(1, 8)]  # the fifth is the killer
    with ProcessEvaluator(2, crashing_task) as pool:
        results = pool.evaluate(tasks)
        again = pool.evaluate(tasks[:2])  # the pool was rebuilt and still serves
    expected = SerialEvaluator(slow_task).evaluate(tasks)
    assert results[:4] + results[5:] == expected[:4] + expected[5:]
    assert results[4] == crashed(tasks[4])
    assert results[4].fitness == (0.0, 0.0) and results[4].disqualified == (CRASHED, CRASHED)
    assert again == expected[:2]
    assert crashed(Check(box(0.5), None)) == Checked(CRASHED, 0)


def test_closed_pool_refuses_work(monkeypatch):
    monkeypatch.syspath_prepend(ROOT)
    pool = ProcessEvaluator(1, slow_task)
    pool.close()
    with pytest.raises(RuntimeError, match="closed"):
        pool.evaluate(TASKS)


def test_start_method_is_never_fork():
    assert default_start_method() in ("forkserver", "spawn")


def test_make_evaluator_runs_tasks_in_worker_processes_even_for_one():
    for workers in (1, 2):
        pool = make_evaluator(workers, slow_task)
        try:
            assert isinstance(pool, ProcessEvaluator) and pool.workers == workers
        finally:
            pool.close()


def test_stragglers_cut_the_costliest_fraction_deterministically():
    costs = [5, 90, 7, 90, 1, 60, 3, 2, 8, 4]
    assert stragglers(costs, 0.2) == [3, 1]  # equal costs: the later contest first
    assert stragglers(costs, 0.3) == [3, 1, 5]
    assert stragglers(costs, 0.0) == []
    assert stragglers(costs, 0.09) == []  # floor(0.9) contests
    assert stragglers(list(range(300)), 0.02) == [299, 298, 297, 296, 295, 294]
    assert stragglers([], 0.5) == []


# --- poses travel with their genome's matches (issue 7: no genome is relaxed twice) ---


def _reacher_pair():
    from bestiary.genome.io import load

    examples = Path(ROOT) / "examples" / "genomes"
    return load(examples / "reacher.json"), load(examples / "worm.json")


def _counting_preparations(monkeypatch):
    from bestiary import contest
    from bestiary.compute import PREPARATIONS

    prepared = []
    real = contest.prepare
    monkeypatch.setattr(contest, "prepare", lambda c, cfg: prepared.append(c) or real(c, cfg))
    PREPARATIONS.clear()
    return prepared


def test_a_match_carrying_its_checks_poses_relaxes_nobody_again_and_plays_the_same(monkeypatch):
    from bestiary import contest
    from bestiary.compute import PREPARATIONS, perform

    a, b = _reacher_pair()
    config = contest.ContestConfig(seconds=1.0)
    prepared = _counting_preparations(monkeypatch)
    poses = [perform(Check(g, config)).pose for g in (a, b)]
    assert all(p is not None and p.qpos is not None and p.cost > 0 for p in poses)
    assert len(prepared) == 2
    PREPARATIONS.clear()  # as in a worker that checked neither genome
    posed = perform(Match(a, b, config, poses=(poses[0], None)))
    assert prepared[2:] == [b]  # only the side without a pose was prepared here
    PREPARATIONS.clear()
    plain = perform(Match(a, b, config))
    assert posed == plain and posed.cost == plain.cost
    assert Match(a, b, config, poses=(poses[0], None)) == Match(a, b, config)  # poses are no part of a job


class _Recording:
    """An evaluator that runs `perform` here and keeps every job it was given."""

    def __init__(self):
        from bestiary.compute import perform

        self.jobs, self.inner = [], SerialEvaluator(perform)

    def evaluate(self, tasks, progress=None):
        self.jobs.extend(tasks)
        return self.inner.evaluate(tasks, progress)

    def close(self):
        pass


def test_the_caching_evaluator_sends_checked_poses_with_later_matches(monkeypatch):
    from bestiary import contest
    from bestiary.compute import CachingEvaluator

    a, b = _reacher_pair()
    config = contest.ContestConfig(seconds=1.0)
    inner = _Recording()
    evaluator = CachingEvaluator(inner)
    checked = evaluator.evaluate([Check(a, config), Check(b, config)])
    evaluator.evaluate([Match(a, b, config), Match(b, box(0.3), config)])
    first, second = inner.jobs[2:]
    assert first.poses == (checked[0].pose, checked[1].pose)
    assert second.poses == (checked[1].pose, None)  # box(0.3) was never checked


def _descendants(pid: int) -> set[int]:
    """The processes below `pid` (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(ppid, []).append(int(entry))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            found.add(child)
            todo.append(child)
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has ended


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree from Linux's /proc")
@pytest.mark.parametrize("how", ["SIGTERM", "SIGKILL", "SIGABRT"])  # SIGABRT: as a crash in native code ends it
def test_workers_end_when_their_driver_ends_however_it_ends(tmp_path: Path, how: str) -> None:
    import signal
    import sqlite3
    import subprocess
    import sys

    out = tmp_path / "run"
    driver = subprocess.Popen([sys.executable, "-m", "bestiary.cli", "evolve", "--population", "6",
                               "--generations", "500", "--seconds", "0.5", "--workers", "2", "--out", str(out)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # until the pool has played a generation
            try:
                with sqlite3.connect(out / "run.db", timeout=1) as db:
                    if db.execute("SELECT COUNT(*) FROM generations").fetchone()[0] >= 1:
                        break
            except sqlite3.Error:
                pass
            time.sleep(0.1)
        below = _descendants(driver.pid)
        assert len(below) >= 3, below  # the fork server and two workers at least
        os.kill(driver.pid, getattr(signal, how))
        driver.wait(timeout=30)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and any(_alive(p) for p in below):
            time.sleep(0.1)
        assert not [p for p in below if _alive(p)]
    finally:
        if driver.poll() is None:
            driver.kill()
