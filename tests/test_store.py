"""run.db: schema, atomic generations, genome encoding, old schemas, and clear errors for damage."""

import json
import shutil
import sqlite3
import zlib
from pathlib import Path

import numpy as np
import pytest

from bestiary.genome.io import to_dict
from bestiary.genome.random import random_genome
from bestiary.store import (
    SCHEMA_VERSION,
    Store,
    StoreError,
    StoreWriteError,
    decode_genome,
    encode_genome,
    split_reason,
)

# A run directory written by Bestiary 0.1.0 with schema 1 (zlib genome blobs): 2 species of 4,
# 2 generations, seed 3, on tests/evolution/test_run.py's fake contest.
SCHEMA_1_RUN = Path(__file__).parent / "data" / "run-schema-1"


def rows(g, cut=0):
    genome = encode_genome(random_genome(np.random.default_rng(g)))
    generation = {"generation": g, "complete": 1, "contests": 1, "cut": cut, "cost": 10, "rounds": 1,
                  "wall_seconds": 0.1}
    species = [{"generation": g, "species": 0, "best_index": 0, "best_fitness": 1.2, "best_distance": 0.5,
                "mean_fitness": 1.0, "mean_parts": 2.0, "viable": 2, "disqualified": 0, "cut": 0}]
    individuals = [{"generation": g, "species": 0, "idx": i, "genome": genome, "operator": "random",
                    "parent_a": None, "parent_b": None, "fitness": 1.2 - i, "viable": 1, "standing": None, "reason": None,
                    "parts": 2, "contests": 1} for i in range(2)]
    contests = [{"generation": g, "number": 0, "batch": 0, "species_a": 0, "index_a": 0, "species_b": 0,
                 "index_b": 1, "counts_a": 1, "counts_b": 1, "fitness_a": 1.2, "fitness_b": 0.8,
                 "distance_a": 0.5, "distance_b": 0.7, "disqualified_a": None, "disqualified_b": None,
                 "ended": "time", "cost": 10, "steps": 5, "sim_time": 0.01, "cut": cut}]
    return generation, species, individuals, contests


def test_genomes_are_stored_as_json_text_of_the_file_form():
    g = random_genome(np.random.default_rng(5))
    text = encode_genome(g)
    assert isinstance(text, str) and json.loads(text) == to_dict(g)
    assert decode_genome(text) == g
    assert decode_genome(zlib.compress(text.encode())) == g  # schema 1's form


def test_a_plain_sqlite_client_reads_the_genomes(tmp_path):
    with Store.create(tmp_path, {}) as store:
        store.write_generation(*rows(0))
    db = sqlite3.connect(tmp_path / "run.db")
    (dimensions,), = db.execute("SELECT json_extract(genome, '$.nodes[0].dimensions') FROM individuals "
                                "WHERE idx = 1").fetchall()
    assert json.loads(dimensions) == list(random_genome(np.random.default_rng(0)).nodes[0].dimensions)


def test_create_write_and_read(tmp_path):
    with Store.create(tmp_path, {"config": "x = 1"}) as store:
        assert store.last_complete() == -1
        store.write_generation(*rows(0))
        store.write_generation(*rows(1))
    with Store.open(tmp_path) as store:
        assert store.meta("schema") == str(SCHEMA_VERSION) and store.meta("config") == "x = 1"
        assert store.last_complete() == 1
        assert [r["idx"] for r in store.table("individuals", 1)] == [0, 1]
        assert store.genome(1, 0, 1) == random_genome(np.random.default_rng(1))
    db = sqlite3.connect(tmp_path / "run.db")
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_a_failed_generation_write_leaves_nothing_behind(tmp_path):
    with Store.create(tmp_path, {}) as store:
        store.write_generation(*rows(0))
        generation, species, individuals, contests = rows(1)
        broken = [dict(c, ended=None) for c in contests]  # NOT NULL violated at the last table but one
        with pytest.raises(sqlite3.IntegrityError):
            store.write_generation(generation, species, individuals, broken)
        assert store.last_complete() == 0
        assert store.table("individuals", 1) == [] and store.table("contests", 1) == []


def test_rewriting_a_generation_replaces_it(tmp_path):
    with Store.create(tmp_path, {}) as store:
        store.write_generation(*rows(0))
        store.write_generation(*rows(0, cut=1))
        assert [r["cut"] for r in store.table("contests")] == [1]


def test_read_only_open_refuses_writes(tmp_path):
    Store.create(tmp_path, {}).close()
    with Store.open(tmp_path) as store, pytest.raises(StoreWriteError, match="cannot write: the file or its file "
                                                                             "system is read-only"):
        store.write_generation(*rows(0))


def test_a_second_database_is_refused(tmp_path):
    Store.create(tmp_path, {}).close()
    with pytest.raises(StoreError, match="already exists"):
        Store.create(tmp_path, {})


@pytest.mark.parametrize("damage, message", [
    (lambda p: p.write_bytes(b"garbage" * 500), "damaged or not a Bestiary run database"),
    (lambda p: p.write_bytes(b""), "not a Bestiary run database (no table meta)"),
    (lambda p: sqlite3.connect(p).execute("CREATE TABLE other (x)"), "not a Bestiary run database"),
])
def test_damage_is_reported_clearly(tmp_path, damage, message):
    damage(tmp_path / "run.db")
    with pytest.raises(StoreError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Store.open(tmp_path)


def test_a_truncated_database_is_reported(tmp_path):
    with Store.create(tmp_path, {}) as store:
        for g in range(5):
            store.write_generation(*rows(g))
        store._db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    path = tmp_path / "run.db"
    path.write_bytes(path.read_bytes()[: 4096 + 100])
    with pytest.raises(StoreError, match="damaged"), Store.open(tmp_path) as store:
        store.table("individuals")


def test_a_newer_schema_is_refused(tmp_path):
    Store.create(tmp_path, {}).close()
    db = sqlite3.connect(tmp_path / "run.db")
    db.execute("UPDATE meta SET value = '99' WHERE key = 'schema'")
    db.commit()
    with pytest.raises(StoreError, match="schema version 99"):
        Store.open(tmp_path)


def test_missing_directory_and_database(tmp_path):
    with pytest.raises(StoreError, match="no such run directory"):
        Store.open(tmp_path / "nope")
    with pytest.raises(StoreError, match="not a run directory"):
        Store.open(tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(StoreError, match=r"file: not a directory \(a run directory holds run.db\)"):
        Store.open(tmp_path / "file")


@pytest.mark.parametrize("damaged, error", [(b"x\x9c broken", "Error -3"), ('{"format": 1, "nod', "Unterminated string")])
def test_a_damaged_genome_is_reported_with_the_run_and_the_individual(tmp_path, damaged, error):
    with Store.create(tmp_path, {}) as store:
        generation, species, individuals, contests = rows(0)
        individuals[1]["genome"] = damaged
        store.write_generation(generation, species, individuals, contests)
        assert store.genome(0, 0, 0) == random_genome(np.random.default_rng(0))
        expected = f"{tmp_path}: the stored genome of individual 1 of species 0 in generation 0 is damaged ({error}"
        for read in (lambda: store.genome(0, 0, 1), lambda: store.decode(store.table("individuals")[1])):
            with pytest.raises(StoreError) as e:
                read()
            assert str(e.value).startswith(expected) and "\n" not in str(e.value)


# --- schema 1 (zlib blobs, before genomes were JSON text) ---


@pytest.fixture
def schema_1_run(tmp_path):
    return Path(shutil.copytree(SCHEMA_1_RUN, tmp_path / "old"))


def test_a_schema_1_database_is_read(schema_1_run):
    with Store.open(schema_1_run) as store:
        assert store.schema == 1 and store.last_complete() == 1
        rows_ = store.table("individuals")
        assert len(rows_) == 2 * 2 * 4 and all(isinstance(r["genome"], bytes) for r in rows_)
        genomes = [store.decode(r) for r in rows_]
        assert store.genome(1, 1, 3) == genomes[-1]
        assert len({encode_genome(g) for g in genomes}) > 4  # real, distinct genomes


def test_upgrading_a_schema_1_database_keeps_every_genome_as_json_text(schema_1_run):
    with Store.open(schema_1_run) as store:
        before = [store.decode(r) for r in store.table("individuals")]
    with Store.open(schema_1_run, write=True) as store:
        with pytest.raises(StoreError, match="schema version 1; upgrade"):
            store.write_generation(*rows(2))
        store.upgrade()
        assert store.schema == SCHEMA_VERSION
        store.upgrade()  # nothing left to do
    with Store.open(schema_1_run) as store:
        assert store.meta("schema") == str(SCHEMA_VERSION)
        assert [store.decode(r) for r in store.table("individuals")] == before
    db = sqlite3.connect(schema_1_run / "run.db")
    assert {t for (t,) in db.execute("SELECT typeof(genome) FROM individuals")} == {"text"}
    assert db.execute("SELECT json_extract(genome, '$.format') FROM individuals LIMIT 1").fetchone() == (1,)


def test_an_upgrade_that_meets_a_damaged_genome_changes_nothing(schema_1_run):
    db = sqlite3.connect(schema_1_run / "run.db")
    db.execute("UPDATE individuals SET genome = x'789c00' WHERE generation = 1 AND species = 0 AND idx = 2")
    db.commit()
    db.close()
    with Store.open(schema_1_run, write=True) as store:
        with pytest.raises(StoreError, match="individual 2 of species 0 in generation 1 is damaged"):
            store.upgrade()
        assert store.schema == 1
    db = sqlite3.connect(schema_1_run / "run.db")
    assert db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone() == ("1",)
    assert {t for (t,) in db.execute("SELECT typeof(genome) FROM individuals")} == {"blob"}


@pytest.mark.parametrize(("reason", "split"), [
    ("not viable: too tall", ("not viable", "too tall")),
    ("disqualified: energy leak (gained more energy than its motors supplied)",
     ("disqualified", "energy leak (gained more energy than its motors supplied)")),
    ("cut", ("cut", None)), ("no opponent", ("no opponent", None)), (None, (None, None)),
    ("something else", (None, "something else")),
])
def test_an_old_reason_splits_into_standing_and_detail(reason, split):
    assert split_reason(reason) == split


def test_an_old_database_reads_and_upgrades_with_the_standing_apart_from_the_reason(schema_1_run):
    """Schemas 1 and 2 kept "not viable: too tall" in one column; schema 3 keeps the kind apart."""
    def kinds(store):
        return sorted((r["standing"], r["reason"]) for r in store.table("individuals") if r["standing"])

    with Store.open(schema_1_run) as store:
        assert kinds(store) == [("not viable", "too tall")]
    with Store.open(schema_1_run, write=True) as store:
        store.upgrade()
        assert kinds(store) == [("not viable", "too tall")]
    db = sqlite3.connect(schema_1_run / "run.db")
    assert db.execute("SELECT standing, reason FROM individuals WHERE standing IS NOT NULL").fetchall() == [
        ("not viable", "too tall")]
