"""Evolution runs end to end, mostly on a cheap fake contest: determinism across evaluators,
exact resume after SIGKILL, straggler cuts, viability culling, initial redraws, seeding."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

import pytest

from bestiary.compute import Check, Checked, ProcessEvaluator, SerialEvaluator
from bestiary.contest import ContestConfig, ContestResult
from bestiary.evolution import config as config_io
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.patterns import expected_contests
from bestiary.evolution.run import Progress, evolve, open_run, resume
from bestiary.genome.io import save
from bestiary.genome.model import Genome
from bestiary.store import SCHEMA_VERSION, StoreError, decode_genome
from bestiary.world.guards import GuardConfig

ROOT = str(Path(__file__).resolve().parents[2])

from bestiary.versions import PHYSICS_VERSION as _P  # noqa: E402

NOW, NEXT = str(_P), str(_P + 1)  # the physics version here and a different one


# --- a fake contest: deterministic, cheap, and rewarding something mutation can change ---


def _distance(g: Genome) -> float:
    return 3.0 / (1.0 + sum(n.dimensions[0] for n in g.nodes))  # longer creatures get closer


def _cost(g: Genome) -> int:
    return 100 * sum(len(n.neurons) + 1 for n in g.nodes) + int(1000 * g.nodes[0].dimensions[1])


def fake_task(task):
    """Stands in for bestiary.compute.perform."""
    if isinstance(task, Check):
        g = task.genome
        return Checked("too tall" if g.nodes[0].dimensions[2] > 0.6 else None, len(g.nodes))
    da, db = _distance(task.a), _distance(task.b)
    cost = _cost(task.a) + _cost(task.b)
    if task.config.max_cost is not None and cost > task.config.max_cost:
        return ContestResult((0.0, 0.0), (da, db), (None, None), 0.5, 250, "cut", task.config.max_cost)
    fa = 1.0 + (db - da) / (da + db)
    return ContestResult((fa, 2.0 - fa), (da, db), (None, None), 1.0, 500, "time", cost)


def slow_fake_task(task):
    """fake_task, slowly: for runs that are killed in the middle."""
    time.sleep(0.02)
    return fake_task(task)


def unlucky_task(task):
    """fake_task where most genomes are not viable."""
    if isinstance(task, Check):
        return Checked(None if task.genome.nodes[0].dimensions[2] < 0.12 else "unlucky", len(task.genome.nodes))
    return fake_task(task)


SMALL = RunConfig(species=2, population=6, generations=4, seed=3)


def run_serial(tmp_path, config=SMALL, name="run", task=fake_task, **kw):
    return evolve(config, tmp_path / name, evaluator=SerialEvaluator(task), **kw)


def snapshot(path):
    """Everything a run produced, without the one non-reproducible column (wall time)."""
    db = sqlite3.connect(Path(path) / "run.db")
    db.row_factory = sqlite3.Row  # rows by column name: an upgraded database adds columns at the end
    out = {name: [tuple(sorted(dict(r).items())) for r in db.execute(f"SELECT * FROM {name} ORDER BY 1, 2, 3")]
           for name in ("individuals", "contests", "species_metrics")}
    out["generations"] = db.execute(
        "SELECT generation, complete, contests, cut, cost, rounds FROM generations ORDER BY 1").fetchall()
    db.close()
    return out


# --- determinism ---


def test_serial_and_two_process_runs_are_identical(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(ROOT)  # the workers import fake_task from this module
    serial = run_serial(tmp_path, name="serial")
    with ProcessEvaluator(2, fake_task) as pool:
        parallel = evolve(SMALL, tmp_path / "parallel", evaluator=pool)
    assert snapshot(serial.path) == snapshot(parallel.path)
    assert len(snapshot(serial.path)["individuals"]) == 4 * 2 * 6
    # Something happened: the children differ from their parents.
    operators = {row["operator"] for row in serial.individuals(3)}
    assert operators & {"asexual", "crossover", "graft"} and "survivor" in operators


def test_a_different_seed_gives_a_different_run(tmp_path):
    a = run_serial(tmp_path, name="a")
    b = run_serial(tmp_path, replace(SMALL, seed=4), name="b")
    assert snapshot(a.path)["individuals"] != snapshot(b.path)["individuals"]


def test_run_killed_mid_generation_and_resumed_equals_an_uninterrupted_one(tmp_path, kill_mid_run):
    config = replace(SMALL, generations=7)
    whole = run_serial(tmp_path, config, name="whole")
    config_io.save(config, tmp_path / "config.toml")
    out = tmp_path / "killed"
    script = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "from tests.evolution.test_run import slow_fake_task\n"
        "from bestiary.compute import SerialEvaluator\n"
        "from bestiary.evolution import config, run\n"
        "run.evolve(config.load(sys.argv[2]), sys.argv[3], evaluator=SerialEvaluator(slow_fake_task))\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script, ROOT, str(tmp_path / "config.toml"), str(out)],
                             stderr=subprocess.PIPE)
    kill_mid_run(child, out, timeout=60, settle=0.15)  # into the next generation
    interrupted = open_run(out)
    assert 2 <= interrupted.generations < config.generations
    resumed = resume(out, evaluator=SerialEvaluator(fake_task))
    assert resumed.generations == config.generations
    assert snapshot(resumed.path) == snapshot(whole.path)


def test_resume_extends_a_finished_run_as_if_it_had_been_longer(tmp_path):
    short = run_serial(tmp_path, replace(SMALL, generations=2), name="short")
    resume(short.path, evaluator=SerialEvaluator(fake_task), generations=4)
    assert snapshot(short.path) == snapshot(run_serial(tmp_path, name="long").path)
    assert config_io.load(short.path / "config.toml").generations == 4


# --- what a generation records ---


@pytest.mark.parametrize("pattern, species", [("all-vs-all", 2), ("random", 2), ("k-random", 3),
                                               ("tournament", 1), ("all-vs-best", 1), ("all-vs-best", 3)])
def test_contests_per_generation_follow_the_pattern(tmp_path, pattern, species):
    config = replace(SMALL, pattern=pattern, species=species, generations=2, opponents=2)
    run = run_serial(tmp_path, config, task=all_viable_task)
    for m in run.metrics:
        assert m["contests"] == expected_contests(pattern, species, 6, 2)


def all_viable_task(task):
    """fake_task with every genome viable."""
    if isinstance(task, Check):
        return Checked(None, len(task.genome.nodes))
    return fake_task(task)


def test_fitness_is_the_mean_of_counted_contests_and_the_not_viable_play_none(tmp_path):
    run = run_serial(tmp_path, replace(SMALL, straggler_fraction=0.0, pattern="k-random", opponents=2))
    for g in range(run.generations):
        scores = defaultdict(list)
        played = set()
        for c in run.contests(g):
            for side in "ab":
                who = (c[f"species_{side}"], c[f"index_{side}"])
                played.add(who)
                if c[f"counts_{side}"]:
                    scores[who].append(c[f"fitness_{side}"])
        for row in run.individuals(g):
            who = (row["species"], row["idx"])
            if not row["viable"]:
                assert row["fitness"] == 0 and (row["standing"], row["reason"]) == ("not viable", "too tall")
                assert who not in played
            else:
                assert row["reason"] is None and row["contests"] == len(scores[who]) >= 2
                assert row["fitness"] == pytest.approx(sum(scores[who]) / len(scores[who]))


def test_stragglers_are_cut_with_zero_fitness_and_recorded(tmp_path):
    run = run_serial(tmp_path, replace(SMALL, straggler_fraction=0.25, pattern="all-vs-all"))
    for g, m in enumerate(run.metrics):
        contests = run.contests(g)
        cut = [c for c in contests if c["cut"]]
        assert m["cut"] == len(cut) == int(0.25 * len(contests)) > 0
        kept_costs = [c["cost"] for c in contests if not c["cut"]]
        assert min(c["cost"] for c in cut) >= max(kept_costs)
        rows = {(r["species"], r["idx"]): r for r in run.individuals(g)}
        for c in cut:
            for side in "ab":
                row = rows[(c[f"species_{side}"], c[f"index_{side}"])]
                assert row["fitness"] == 0 and (row["standing"], row["reason"]) == ("cut", None)
        assert sum(m["cut_individuals"]) == sum(r["standing"] == "cut" for r in rows.values())


def test_contests_over_the_cost_budget_are_cut(tmp_path):
    run = run_serial(tmp_path, replace(SMALL, straggler_fraction=0.0, contest_max_cost=1500))
    contests = run.contests()
    over = [c for c in contests if c["ended"] == "cut"]
    assert over and all(c["cut"] for c in over)
    assert all(c["ended"] != "cut" for c in contests if not c["cut"])
    for c in over:
        if c["counts_a"]:
            (row,) = [r for r in run.individuals(c["generation"])
                      if (r["species"], r["idx"]) == (c["species_a"], c["index_a"])]
            assert row["fitness"] == 0 and (row["standing"], row["reason"]) == ("cut", None)


def test_generation_zero_is_redrawn_until_enough_can_survive(tmp_path):
    config = replace(SMALL, population=10, generations=1)
    run = run_serial(tmp_path, config, task=unlucky_task)
    (m,) = run.metrics
    assert m["rounds"] > 1
    rows = run.individuals(0)
    for s in range(2):
        assert sum(r["fitness"] > 0 for r in rows if r["species"] == s) >= 2  # 10 * 0.2 survive
    bounded = run_serial(tmp_path, replace(config, initial_rounds=1), name="bounded", task=unlucky_task)
    assert bounded.metrics[0]["rounds"] == 1


def test_seeded_species_start_from_the_seed_and_its_mutants(tmp_path):
    seed = next(decode_genome(r[0]) for r in sqlite3.connect(run_serial(tmp_path, name="src").path / "run.db")
                .execute("SELECT genome FROM individuals WHERE generation = 3 AND viable = 1"))
    save(seed, tmp_path / "seed.json")
    run = run_serial(tmp_path, replace(SMALL, generations=1, seed_genomes=(str(tmp_path / "seed.json"),)),
                     name="seeded")
    assert run.genome(0, 0, 0) == seed
    mutants = [run.genome(0, 0, i) for i in range(1, 6)]
    assert all(g != seed for g in mutants)
    rows = run.individuals(0)
    assert {r["operator"] for r in rows if r["species"] == 0} == {"seed"}
    assert {r["operator"] for r in rows if r["species"] == 1} == {"random"}


def test_the_run_object_reads_metrics_and_best(tmp_path):
    events = []

    class Recorder(Progress):
        def batch(self, generation, label, total):
            events.append(("batch", generation, label, total))

        def generation(self, metrics):
            events.append(("generation", metrics["generation"]))

    run = run_serial(tmp_path, progress=Recorder())
    assert run.complete and run.generations == 4 and len(run.metrics) == 4
    assert [e[1] for e in events if e[0] == "generation"] == [0, 1, 2, 3]
    assert all(e[3] > 0 for e in events if e[0] == "batch")
    for g, m in enumerate(run.metrics):
        for s in range(2):
            rows = [r for r in run.individuals(g) if r["species"] == s]
            best = max(rows, key=lambda r: r["fitness"])
            assert m["best_fitness"][s] == best["fitness"]
            assert run.best(g, s) == run.genome(g, s, m["best_index"][s])
    assert run.best() == run.best(3, 0)
    with pytest.raises(ValueError, match="generation: 9 is outside"):
        run.best(9)
    with pytest.raises(ValueError, match="species: 2 is outside"):
        run.best(species=2)


def test_all_vs_best_survivor_at_index_zero_is_the_previous_best(tmp_path):
    run = run_serial(tmp_path)
    for g in range(1, run.generations):
        previous = run.metrics[g - 1]["best_index"]
        for s in range(2):
            assert run.genome(g, s, 0) == run.genome(g - 1, s, previous[s])


# --- bad input ---


def test_an_existing_run_directory_is_refused_and_left_alone(tmp_path):
    run = run_serial(tmp_path)
    before = snapshot(run.path)
    with pytest.raises(StoreError, match="already exists; use `bestiary resume"):
        run_serial(tmp_path)
    assert snapshot(run.path) == before


def test_a_bad_seed_genome_is_refused_before_anything_is_written(tmp_path):
    (tmp_path / "bad.json").write_text("{ not json")
    with pytest.raises(ConfigError, match=r"seed_genomes\[0\]"):
        run_serial(tmp_path, replace(SMALL, seed_genomes=(str(tmp_path / "bad.json"),)))
    assert not (tmp_path / "run").exists()


def test_a_damaged_run_db_is_reported(tmp_path):
    run = run_serial(tmp_path)
    for suffix in ("-wal", "-shm"):
        Path(str(run.path / "run.db") + suffix).unlink(missing_ok=True)
    (run.path / "run.db").write_bytes(b"this is not a database" * 100)
    with pytest.raises(StoreError, match="damaged or not a Bestiary run database"):
        open_run(run.path)
    with pytest.raises(StoreError, match="damaged or not a Bestiary run database"):
        resume(run.path, evaluator=SerialEvaluator(fake_task))
    with pytest.raises(StoreError, match="not a run directory"):
        open_run(tmp_path)


def test_a_run_being_written_is_refused(tmp_path):
    from bestiary.evolution.run import _Lock

    run = run_serial(tmp_path, replace(SMALL, generations=1))
    with _Lock(run.path), pytest.raises(StoreError, match="being written by another process"):
        resume(run.path, evaluator=SerialEvaluator(fake_task), generations=2)
    assert open_run(run.path).config.generations == 1


# --- the real contest, once ---


def test_a_tiny_real_run_is_identical_on_one_and_two_processes(tmp_path):
    config = RunConfig(species=2, population=4, generations=2, seed=1,
                       contest=ContestConfig(seconds=0.5))
    serial = evolve(config, tmp_path / "serial", evaluator=SerialEvaluator())
    with ProcessEvaluator(2) as pool:
        parallel = evolve(config, tmp_path / "parallel", evaluator=pool)
    assert snapshot(serial.path) == snapshot(parallel.path)
    assert any(c["ended"] in ("time", "still") for c in serial.contests())


# --- the run directory appears whole, or not at all ---


def test_a_run_directory_is_never_left_half_made(tmp_path):
    """Kill evolve between making the run directory and committing run.db's schema (SIGKILL,
    from inside the schema's transaction): no run directory is left; evolve then makes it and
    resume, meanwhile, says there is no run."""
    out = tmp_path / "runs" / "killed"
    script = (
        "import os, signal, sys; sys.path.insert(0, sys.argv[1])\n"
        "from contextlib import contextmanager\n"
        "from tests.evolution.test_run import SMALL, fake_task\n"
        "from bestiary import store\n"
        "from bestiary.compute import SerialEvaluator\n"
        "from bestiary.evolution import run\n"
        "@contextmanager\n"
        "def killed(db):\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
        "    yield\n"
        "store._transaction = killed\n"
        "run.evolve(SMALL, sys.argv[2], evaluator=SerialEvaluator(fake_task))\n"
    )
    child = subprocess.run([sys.executable, "-c", script, ROOT, str(out)], capture_output=True, timeout=120)
    assert child.returncode == -signal.SIGKILL, child.stderr.decode()
    partial = [p for p in out.parent.iterdir() if p.name.startswith(".killed.")]
    assert len(partial) == 1 and (partial[0] / "run.db").exists()  # the kill happened mid-creation
    assert not out.exists()
    with pytest.raises(StoreError, match="no such run directory"):
        resume(out, evaluator=SerialEvaluator(fake_task))
    made = run_serial(tmp_path, name="runs/killed")
    assert made.complete and snapshot(made.path) == snapshot(run_serial(tmp_path, name="whole").path)


@pytest.mark.parametrize("failure", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_a_failure_while_making_the_run_directory_leaves_nothing_behind(tmp_path, monkeypatch, failure):
    import bestiary.store

    def fail(*args, **kwargs):
        raise failure

    monkeypatch.setattr(bestiary.store.Store, "create", fail)
    with pytest.raises(StoreError if isinstance(failure, OSError) else KeyboardInterrupt) as e:
        run_serial(tmp_path, name="new/deeper/run")
    if isinstance(failure, OSError):
        assert str(e.value) == (f"cannot create the run directory {tmp_path / 'new/deeper/run'}: "
                                "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_an_empty_directory_is_filled(tmp_path):
    (tmp_path / "run").mkdir()
    assert run_serial(tmp_path).complete


def test_a_new_run_directory_has_the_permissions_of_any_new_directory(tmp_path):
    umask = os.umask(0o022)
    try:
        run = run_serial(tmp_path, replace(SMALL, generations=1))
    finally:
        os.umask(umask)
    assert run.path.stat().st_mode & 0o777 == 0o755


@pytest.mark.parametrize("under", ["file/run", "file/deeper/run"])
def test_a_run_directory_under_a_file_is_refused_clearly(tmp_path, under):
    (tmp_path / "file").write_text("not a directory")
    with pytest.raises(StoreError) as e:
        run_serial(tmp_path, name=under)
    assert str(e.value) == f"cannot create the run directory {tmp_path / under}: {tmp_path / 'file'} is not a directory"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_a_run_directory_where_writing_is_not_permitted_is_refused_clearly(tmp_path, monkeypatch):
    """Root may write anywhere, so the refusal of the file system is simulated: every directory
    made under read-only/ is refused as a read-only directory refuses it (EACCES)."""
    import errno

    (tmp_path / "read-only").mkdir()
    real_mkdir = os.mkdir

    def mkdir(path, *args, **kwargs):
        if str(path).startswith(str(tmp_path / "read-only")):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", mkdir)
    for name in ("read-only/run", "read-only/new/run"):
        with pytest.raises(StoreError) as e:
            run_serial(tmp_path, name=name)
        assert str(e.value) == (f"cannot create the run directory {tmp_path / name}: "
                                f"no permission to write in {tmp_path / 'read-only'}")
    assert list((tmp_path / "read-only").iterdir()) == []


# --- the environment a run was written under ---


def other_environment(monkeypatch, **changes):
    """Make bestiary.versions.environment() report `changes` from now on."""
    from bestiary import versions

    real = versions.environment()
    monkeypatch.setattr(versions, "environment", lambda: {**real, **changes})
    return real


def meta(path, key):
    with sqlite3.connect(Path(path) / "run.db") as db:
        row = db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
    return None if row is None else row[0]


def test_a_run_records_its_environment(tmp_path):
    from importlib.metadata import version

    from bestiary import __version__
    from bestiary.versions import PHYSICS_VERSION

    run = run_serial(tmp_path, replace(SMALL, generations=1))
    assert meta(run.path, "physics_version") == str(PHYSICS_VERSION)
    assert meta(run.path, "bestiary_version") == __version__
    for name in ("mujoco", "numba", "numpy"):
        assert meta(run.path, f"{name}_version") == version(name)
    assert meta(run.path, "reproducible") == "1" and run.reproducible and run.reproducibility_note is None


def test_resume_under_another_environment_is_refused_and_changes_nothing(tmp_path, monkeypatch):
    run = run_serial(tmp_path, replace(SMALL, generations=2))
    before, config_text = snapshot(run.path), (run.path / "config.toml").read_text()
    real = other_environment(monkeypatch, physics=NEXT, mujoco="4.0.2")
    with pytest.raises(StoreError) as e:
        resume(run.path, evaluator=SerialEvaluator(fake_task), generations=4)
    assert str(e.value) == (
        f"{run.path} was written under another environment (physics {NOW} -> {NEXT}, mujoco {real['mujoco']} -> 4.0.2); "
        f"`bestiary resume {run.path} --force` (or resume(..., force=True)) continues it, marked as no longer "
        "reproducible")
    assert snapshot(run.path) == before and (run.path / "config.toml").read_text() == config_text
    assert meta(run.path, "physics_version") == NOW and open_run(run.path).reproducible
    # A complete run has nothing to resume, so nothing to refuse.
    assert resume(run.path, evaluator=SerialEvaluator(fake_task)).reproducible


def test_forced_resume_continues_and_marks_the_run(tmp_path, monkeypatch):
    run = run_serial(tmp_path, replace(SMALL, generations=2))
    other_environment(monkeypatch, physics=NEXT)
    forced = resume(run.path, evaluator=SerialEvaluator(fake_task), generations=3, force=True)
    assert forced.generations == 3 and not forced.reproducible
    assert meta(run.path, "reproducible") == "0" and meta(run.path, "physics_version") == NEXT
    assert forced.reproducibility_note.startswith(f"generations from 2 were run with physics {NOW} -> {NEXT} (resumed by force on ")
    # The fake contest does not depend on the physics: the run went on exactly as before.
    assert snapshot(run.path) == snapshot(run_serial(tmp_path, replace(SMALL, generations=3), name="whole").path)
    # The run now follows the new environment; going back is another change.
    resume(run.path, evaluator=SerialEvaluator(fake_task), generations=4)
    monkeypatch.undo()
    with pytest.raises(StoreError, match=rf"\(physics {NEXT} -> {NOW}\)"):
        resume(run.path, evaluator=SerialEvaluator(fake_task), generations=5)
    resume(run.path, evaluator=SerialEvaluator(fake_task), generations=5, force=True)
    note = open_run(run.path).reproducibility_note
    assert f"generations from 2 were run with physics {NOW} -> {NEXT}" in note and f"; generations from 4 were run with physics {NEXT} -> {NOW}" in note


def test_an_old_run_without_the_record_counts_as_another_environment(tmp_path):
    """A run.db of schema 1 (Bestiary 0.1.0, no environment entries): read as it is, refused by
    resume, then forced: it is upgraded and continues as a run made today would have."""
    import shutil

    from bestiary.versions import PHYSICS_VERSION, environment

    old = Path(shutil.copytree(Path(ROOT) / "tests" / "data" / "run-schema-1", tmp_path / "old"))
    config = replace(SMALL, population=4, generations=2)
    # the timestep and energy slacks of Bestiary 0.1.0, stored in its config
    old_guard = GuardConfig(passive_tolerance=0.05, balance_tolerance=0.5, balance_fraction=0.1)
    config = replace(config, contest=replace(config.contest, timestep=0.002, guard=old_guard))
    assert open_run(old).config == config and open_run(old).generations == 2
    with pytest.raises(StoreError, match=rf"\(physics unknown -> {PHYSICS_VERSION}, "
                                         rf"mujoco unknown -> {environment()['mujoco']}, "):
        resume(old, evaluator=SerialEvaluator(fake_task), generations=3)
    resume(old, evaluator=SerialEvaluator(fake_task), generations=3, force=True)
    assert meta(old, "schema") == str(SCHEMA_VERSION) and not open_run(old).reproducible
    new = run_serial(tmp_path, replace(config, generations=3), name="new")
    assert snapshot(old) == snapshot(new.path)


# --- caches never change results (issue 7) ---


class _NoCache:
    """A stand-in for CachingEvaluator that runs every task."""

    def __init__(self, inner):
        self.inner = inner

    def evaluate(self, tasks, progress=None):
        return self.inner.evaluate(tasks, progress)

    def close(self):
        self.inner.close()


def test_a_cached_and_an_uncached_run_are_identical(tmp_path, monkeypatch):
    # real contests: results by task (the run's evaluator cache) and preparations by genome
    # (compute.PREPARATIONS) are reused in one run, recomputed every time in the other
    from bestiary import contest
    from bestiary.compute import PREPARATIONS, perform

    config = replace(SMALL, population=6, generations=4, contest=replace(SMALL.contest, seconds=1.0))
    prepared = []
    real = contest.prepare
    monkeypatch.setattr(contest, "prepare", lambda c, cfg: prepared.append(c) or real(c, cfg))
    PREPARATIONS.clear()
    cached = evolve(config, tmp_path / "cached", evaluator=SerialEvaluator(perform))
    reused = len(prepared)
    monkeypatch.setattr(PREPARATIONS, "capacity", 0)
    monkeypatch.setattr("bestiary.evolution.run.CachingEvaluator", _NoCache)
    PREPARATIONS.clear()
    prepared.clear()
    uncached = evolve(config, tmp_path / "uncached", evaluator=SerialEvaluator(perform))
    assert snapshot(cached.path) == snapshot(uncached.path)
    assert len(prepared) > reused  # the caches did save work in the first run
    assert sum(r["contests"] for r in cached.metrics) > 0
