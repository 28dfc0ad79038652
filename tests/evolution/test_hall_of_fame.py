"""The hall of fame (issue 10 item 3): who meets which earlier champion, how many contests,
determinism across workers and resumption, and what counts for whom. On test_run's fake contest."""

import sqlite3
from collections import defaultdict
from dataclasses import replace

import numpy as np
import pytest
from typer.testing import CliRunner

from bestiary.cli import app
from bestiary.compute import ProcessEvaluator, SerialEvaluator
from bestiary.evolution.config import ConfigError, RunConfig
from bestiary.evolution.patterns import expected_contests, hall_contests, hall_of_fame
from bestiary.evolution.run import evolve, open_run, resume
from tests.evolution.test_run import ROOT, all_viable_task, fake_task, run_serial, snapshot

HALL = RunConfig(species=2, population=6, generations=5, seed=3, hall_of_fame=2)


def hall_rows(run, generation=None):
    return [c for c in run.contests(generation) if c["generation_b"] is not None]


# --- the draw itself ---


def test_each_member_meets_the_same_k_distinct_champions_of_the_other_species():
    best = [[0, 3, 1, 0], [2, 2, 5, 4]]  # best index of each species in generations 0..3
    eligible = [[0, 1, 4], [0, 2, 3, 5]]
    pairings = hall_of_fame(eligible, best, 3, [np.random.default_rng(s) for s in range(2)])
    assert len(pairings) == 3 * 3 + 4 * 3
    for s, members in enumerate(eligible):
        met = defaultdict(list)
        for p in pairings:
            if p.a[0] == s:
                assert p.counts == (True, False) and p.b[0] == 1 - s
                assert p.b[1] == best[1 - s][p.b_generation]
                met[p.a[1]].append(p.b_generation)
        assert sorted(met) == members
        drawn = {tuple(g) for g in met.values()}
        assert len(drawn) == 1 and len(set(next(iter(drawn)))) == 3  # the same three, distinct


def test_a_hall_smaller_than_k_is_met_whole_and_one_species_meets_its_own_past():
    pairings = hall_of_fame([[0, 1]], [[4, 2]], 5, [np.random.default_rng(0)])
    assert sorted((p.a, p.b_generation, p.b) for p in pairings) == [
        ((0, 0), 0, (0, 4)), ((0, 0), 1, (0, 2)), ((0, 1), 0, (0, 4)), ((0, 1), 1, (0, 2))]
    assert hall_of_fame([[0, 1], [0]], [[], []], 3, [np.random.default_rng(0)] * 2) == []


def test_the_draw_follows_its_stream():
    best = [list(range(10)), list(range(10))]
    draws = {tuple(p.b_generation for p in hall_of_fame([[0], [0]], best, 3, [np.random.default_rng(seed)] * 2))
             for seed in range(6)}
    assert len(draws) > 1


# --- in a run ---


def test_hall_opponents_are_the_stored_champions_of_earlier_generations_of_other_species(tmp_path):
    config = replace(HALL, species=3, generations=4)
    run = run_serial(tmp_path, config)
    metrics = run.metrics
    for g in range(run.generations):
        rows = hall_rows(run, g)
        assert bool(rows) == (g > 0)
        for c in rows:
            assert c["generation_b"] < g and c["species_b"] != c["species_a"]
            assert c["index_b"] == metrics[c["generation_b"]]["best_index"][c["species_b"]]
            assert (c["counts_a"], c["counts_b"]) == (1, 0)
            assert c["batch"] == max(r["batch"] for r in run.contests(g))  # the generation's last batch


def test_hall_contests_play_the_stored_champion_genome(tmp_path):
    """The genome a hall contest plays is the champion stored for that generation: the fake
    contest's distances are a function of the two genomes."""
    from tests.evolution.test_run import _distance

    run = run_serial(tmp_path, HALL)
    for c in hall_rows(run):
        champion = run.best(c["generation_b"], c["species_b"])
        assert c["distance_b"] == pytest.approx(_distance(champion))
        assert c["distance_a"] == pytest.approx(_distance(run.genome(c["generation"], c["species_a"], c["index_a"])))


@pytest.mark.parametrize("species, k, only", [(2, 2, False), (2, 3, True), (1, 2, False), (3, 1, False)])
def test_contests_per_generation_add_the_hall(tmp_path, species, k, only):
    config = replace(HALL, species=species, hall_of_fame=k, hall_of_fame_only=only)
    run = run_serial(tmp_path, config, task=all_viable_task)
    for m in run.metrics:
        g = m["generation"]
        pattern = expected_contests(config.pattern, species, 6) if not (only and g > 0) else 0
        assert m["contests"] == pattern + hall_contests(species, 6, k, g)
        assert len(hall_rows(run, g)) == hall_contests(species, 6, k, g)
        assert hall_contests(species, 6, k, g) == species * 6 * min(k, max(species - 1, 1) * g)


def test_hall_contests_count_for_the_member_only(tmp_path):
    run = run_serial(tmp_path, replace(HALL, straggler_fraction=0.0), task=all_viable_task)
    for g in range(1, run.generations):
        scores = defaultdict(list)
        for c in run.contests(g):
            for side in "ab":
                if c[f"counts_{side}"]:
                    scores[(c[f"species_{side}"], c[f"index_{side}"])].append(c[f"fitness_{side}"])
        for row in run.individuals(g):
            who = (row["species"], row["idx"])
            # all-vs-best: one contest against the other species' best, plus min(K, g) champions
            assert row["contests"] == len(scores[who]) == 1 + min(2, g)
            assert row["fitness"] == pytest.approx(sum(scores[who]) / len(scores[who]))


def test_with_hall_of_fame_only_the_pattern_plays_generation_zero_alone(tmp_path):
    run = run_serial(tmp_path, replace(HALL, hall_of_fame_only=True), task=all_viable_task)
    assert not hall_rows(run, 0) and run.contests(0)
    for g in range(1, run.generations):
        assert all(c["generation_b"] is not None for c in run.contests(g))


def test_hall_runs_are_identical_on_one_and_two_processes(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(ROOT)  # the workers import fake_task from test_run
    serial = run_serial(tmp_path, HALL, name="serial")
    with ProcessEvaluator(2, fake_task) as pool:
        parallel = evolve(HALL, tmp_path / "parallel", evaluator=pool)
    assert snapshot(serial.path) == snapshot(parallel.path)
    assert hall_rows(serial)
    again = run_serial(tmp_path, HALL, name="again")
    assert snapshot(again.path) == snapshot(serial.path)


def test_the_hall_changes_the_run(tmp_path):
    off = run_serial(tmp_path, replace(HALL, hall_of_fame=0), name="off")
    on = run_serial(tmp_path, HALL, name="on")
    assert snapshot(off.path)["individuals"] != snapshot(on.path)["individuals"]
    assert not hall_rows(off)


def test_a_resumed_hall_run_equals_an_uninterrupted_one(tmp_path):
    short = run_serial(tmp_path, replace(HALL, generations=2), name="short")
    resume(short.path, evaluator=SerialEvaluator(fake_task), generations=HALL.generations)
    whole = run_serial(tmp_path, HALL, name="whole")
    assert snapshot(short.path) == snapshot(whole.path)
    assert hall_rows(open_run(short.path), 4)


def test_a_schema_3_run_db_reads_and_resumes(tmp_path):
    """Written before the hall of fame: no generation_b column; read as NULL, upgraded on resume."""
    run = run_serial(tmp_path, replace(HALL, hall_of_fame=0, generations=2))
    with sqlite3.connect(run.path / "run.db") as db:
        for column in ("generation_b", "behaviour_a", "behaviour_b"):  # schema 3 had none of them
            db.execute(f"ALTER TABLE contests DROP COLUMN {column}")
        db.execute("UPDATE meta SET value = '3' WHERE key = 'schema'")
    assert all(c["generation_b"] is None for c in open_run(run.path).contests())
    resume(run.path, evaluator=SerialEvaluator(fake_task), generations=3)
    whole = run_serial(tmp_path, replace(HALL, hall_of_fame=0, generations=3), name="whole")
    assert snapshot(run.path) == snapshot(whole.path)


def test_a_schema_4_run_db_reads_and_resumes(tmp_path):
    """Written before the behaviour was kept: no behaviour columns; read as NULL, upgraded on resume."""
    run = run_serial(tmp_path, replace(HALL, generations=2))
    with sqlite3.connect(run.path / "run.db") as db:
        for column in ("behaviour_a", "behaviour_b"):
            db.execute(f"ALTER TABLE contests DROP COLUMN {column}")
        db.execute("UPDATE meta SET value = '4' WHERE key = 'schema'")
    assert all(c["behaviour_a"] is None and c["behaviour_b"] is None for c in open_run(run.path).contests())
    resume(run.path, evaluator=SerialEvaluator(fake_task), generations=3)
    whole = run_serial(tmp_path, replace(HALL, generations=3), name="whole")
    assert snapshot(run.path) == snapshot(whole.path)
    with sqlite3.connect(run.path / "run.db") as db:
        assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone() == ("5",)


# --- bad configurations ---


@pytest.mark.parametrize("changes, message", [
    ({"hall_of_fame": -1}, "hall_of_fame: -1 is outside [0, 100]"),
    ({"hall_of_fame": 2.5}, "hall_of_fame: expected an integer, got 2.5"),
    ({"hall_of_fame_only": True}, "hall_of_fame_only: true needs hall_of_fame >= 1"),
    ({"hall_of_fame_only": "yes", "hall_of_fame": 1}, "hall_of_fame_only: expected true or false, got 'yes'"),
    ({"hall_of_fame": 2, "pattern": "solo", "species": 1, "task": "walk"},
     "hall_of_fame: 2 is outside [0, 0] with pattern 'solo'"),
])
def test_bad_hall_settings_are_named(changes, message):
    with pytest.raises(ConfigError) as e:
        RunConfig(**changes)
    assert any(line.startswith(message) for line in e.value.errors), e.value.errors


def test_bad_hall_options_are_one_line(tmp_path):
    bad = CliRunner().invoke(app, ["evolve", "--out", str(tmp_path / "r"), "--hall-of-fame", "-1"])
    assert bad.exit_code == 2
    assert bad.output.strip().splitlines() == ["error: hall_of_fame: -1 is outside [0, 100]"]
    only = CliRunner().invoke(app, ["evolve", "--out", str(tmp_path / "r"), "--hall-of-fame-only"])
    assert only.exit_code == 2 and len(only.output.strip().splitlines()) == 1
    assert "hall_of_fame_only: true needs hall_of_fame >= 1" in only.output
    assert not (tmp_path / "r").exists()


def test_a_real_tiny_hall_run_from_the_command_line(tmp_path):
    out = tmp_path / "run"
    done = CliRunner().invoke(app, ["evolve", "--out", str(out), "--population", "4", "--generations", "2",
                                    "--seconds", "0.5", "--seed", "2", "--hall-of-fame", "1", "--workers", "1"])
    assert done.exit_code == 0, done.output
    assert "all-vs-best + hall of fame 1" in done.output
    run = open_run(out)
    assert run.config.hall_of_fame == 1 and not run.config.hall_of_fame_only
    assert not hall_rows(run, 0) and hall_rows(run, 1)
    assert all(c["generation_b"] == 0 for c in hall_rows(run))
