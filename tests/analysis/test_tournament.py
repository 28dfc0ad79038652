"""Tournaments and run analyses on a cheap fake contest: who played whom and from which side,
the standings' arithmetic, the cache (a repeat plays nothing; an interrupted one resumes),
and the same results on 1 and 2 workers."""

from collections import Counter
from pathlib import Path

import pytest

from bestiary.analysis import arms, referee
from bestiary.analysis.arms import analyze, ciao, panel_genomes
from bestiary.analysis.referee import Referee, genome_key
from bestiary.analysis.tournament import Entrant, entrants, tournament
from bestiary.compute import Check, Checked, Match, SerialEvaluator, make_evaluator
from bestiary.contest import ContestConfig, ContestResult
from bestiary.evolution.config import RunConfig
from bestiary.evolution.run import evolve
from bestiary.genome.io import load

ROOT = str(Path(__file__).resolve().parents[2])
SIDE_BONUS = 0.05  # the fake's first side has an edge, so both sides must be played to cancel it
CONFIG = ContestConfig(seconds=0.5)


def volume(genome) -> float:
    return sum(n.dimensions[0] * n.dimensions[1] * n.dimensions[2] for n in genome.nodes)


def even_fitness(a, b) -> float:
    """a's fitness against b over both sides in the fake: the side bonus cancels."""
    va, vb = volume(a), volume(b)
    return 1.0 + 0.5 * (va - vb) / (va + vb)


def fake_task(task):
    """Stands in for bestiary.compute.perform: the larger creature wins, the first side gets a bonus."""
    if isinstance(task, Check):
        return Checked(None, len(task.genome.nodes))
    fa = min(2.0, max(0.0, even_fitness(task.a, task.b) + SIDE_BONUS))
    return ContestResult((fa, 2.0 - fa), (1.0, 1.0), (None, None), 1.0, 10, "time", 10)


class Recorder:
    """fake_task, counting and remembering each contest it plays (a, b, placement seed)."""

    def __init__(self, fail_after: int | None = None) -> None:
        self.seen: list[tuple[str, str, int | None]] = []
        self.fail_after = fail_after

    def __call__(self, task):
        if self.fail_after is not None and len(self.seen) >= self.fail_after:
            raise KeyboardInterrupt
        self.seen.append((genome_key(task.a), genome_key(task.b), task.config.placement_seed))
        return fake_task(task)


NAMES = ("still", "worm", "reacher", "tree")
FIELD = [Entrant(n, load(f"example:{n}")) for n in NAMES]


def test_every_pair_meets_from_both_sides_and_every_start_once():
    calls = Recorder()
    tournament(FIELD[:3], CONFIG, jitters=2, evaluator=SerialEvaluator(calls))
    keys = [genome_key(e.genome) for e in FIELD[:3]]
    expected = Counter((keys[i], keys[j], s) for i in range(3) for j in range(3) if i != j
                       for s in (None, 0, 1))
    assert Counter(calls.seen) == expected and len(calls.seen) == 3 * 2 * 3


def expected_counts(entrant):
    """(wins, draws, losses) of `entrant` in FIELD's round robin, contest by contest from the fake."""
    counts = [0, 0, 0]
    for other in FIELD:
        if other is entrant:
            continue
        for a, b, mine in ((entrant, other, 0), (other, entrant, 1)):
            f = fake_task(Match(a.genome, b.genome, CONFIG)).fitness
            difference = f[mine] - f[1 - mine]
            counts[0 if difference > 0.01 else 2 if difference < -0.01 else 1] += 1
    return tuple(counts)


def test_standings_count_wins_and_rank_by_rating():
    result = tournament(FIELD, CONFIG, evaluator=SerialEvaluator(fake_task))
    for s in result.standings:
        entrant = next(e for e in FIELD if e.label == s.label)
        assert (s.wins, s.draws, s.losses) == expected_counts(entrant)
        assert s.contests == 2 * (len(FIELD) - 1)
    # reacher (largest) wins all 6; still and tree split their pair by side, worm loses all
    assert [(s.label, s.wins) for s in result.standings] == [("reacher", 6), ("still", 3), ("tree", 3), ("worm", 0)]
    top = result.standings[0]
    assert top.rating > result.standings[1].rating > result.standings[-1].rating
    assert result.standings[1].rating == pytest.approx(result.standings[2].rating)  # same record
    assert sum(s.rating for s in result.standings) == pytest.approx(0.0, abs=1e-6)
    i, j = result.labels.index("still"), result.labels.index("worm")
    assert result.fitness[i][j] == pytest.approx(even_fitness(FIELD[0].genome, FIELD[1].genome))
    assert result.fitness[i][j] + result.fitness[j][i] == pytest.approx(2.0)
    assert result.fitness[i][i] is None and result.contests == 12


def test_a_second_tournament_plays_nothing(tmp_path, monkeypatch):
    cache = tmp_path / "tournament.db"
    first, second = Recorder(), Recorder()
    a = tournament(FIELD, CONFIG, cache=cache, evaluator=SerialEvaluator(first))
    b = tournament(FIELD, CONFIG, cache=cache, evaluator=SerialEvaluator(second))
    assert len(first.seen) == a.played == 12 and len(second.seen) == b.played == 0
    assert a.standings == b.standings and a.fitness == b.fitness
    # nothing left to play: no worker pool is even made
    monkeypatch.setattr(referee, "make_evaluator", lambda *a, **k: pytest.fail("made an evaluator"))
    assert tournament(FIELD, CONFIG, cache=cache).played == 0
    # another contest length is another configuration: played again
    third = Recorder()
    tournament(FIELD[:2], ContestConfig(seconds=0.4), cache=cache, evaluator=SerialEvaluator(third))
    assert len(third.seen) == 2


def test_an_interrupted_tournament_resumes_with_only_the_missing_contests(tmp_path, monkeypatch):
    monkeypatch.setattr(referee, "CHUNK", 2)  # each 2 contests are committed
    cache = tmp_path / "t.db"
    with pytest.raises(KeyboardInterrupt):
        tournament(FIELD, CONFIG, cache=cache, evaluator=SerialEvaluator(Recorder(fail_after=5)))
    rest = Recorder()
    resumed = tournament(FIELD, CONFIG, cache=cache, evaluator=SerialEvaluator(rest))
    assert len(rest.seen) == 12 - 4  # the chunks of 2 that finished were kept
    whole = tournament(FIELD, CONFIG, evaluator=SerialEvaluator(fake_task))
    assert resumed.standings == whole.standings and resumed.fitness == whole.fitness


def test_one_and_two_workers_give_the_same_results(monkeypatch):
    monkeypatch.syspath_prepend(ROOT)  # the workers import fake_task from this module
    results = []
    for workers in (1, 2):
        with make_evaluator(workers, fake_task) as pool:
            results.append(tournament(FIELD, CONFIG, jitters=1, evaluator=pool).to_dict())
    assert results[0] == results[1]
    assert results[0] == tournament(FIELD, CONFIG, jitters=1, evaluator=SerialEvaluator(fake_task)).to_dict()


def test_a_run_brings_each_species_champion(fake_run):
    last = entrants([fake_run])
    assert [e.label for e in last] == ["run:A2", "run:B2"]
    every = entrants([fake_run, "example:worm", "example:worm"], every=2)
    assert [e.label for e in every] == ["run:A0", "run:A2", "run:B0", "run:B2", "example:worm", "example:worm#2"]


# --- run analyses ---


@pytest.fixture(scope="module")
def fake_run(tmp_path_factory):
    config = RunConfig(species=2, population=4, generations=3, seed=1, contest=CONFIG)
    return evolve(config, tmp_path_factory.mktemp("analysis") / "run", evaluator=SerialEvaluator(fake_task)).path


def test_ciao_is_every_champion_against_every_champion_of_the_other_species(fake_run):
    from bestiary.evolution.run import open_run

    run = open_run(fake_run)
    with Referee(CONFIG, evaluator=SerialEvaluator(fake_task)) as judge:
        matrix = ciao(run, referee=judge)
    assert matrix.generations == (0, 1, 2)
    for i, gi in enumerate(matrix.generations):
        for j, gj in enumerate(matrix.generations):
            a, b = run.best(gi, 0), run.best(gj, 1)
            assert matrix.fitness[i][j] == pytest.approx(even_fitness(a, b))
            assert matrix.opponent_fitness[i][j] == pytest.approx(even_fitness(b, a))


def test_a_second_analyze_plays_nothing_and_draws_nothing(fake_run):
    first, second = Recorder(), Recorder()
    one = analyze(fake_run, config=CONFIG, evaluator=SerialEvaluator(first))
    names, _ = panel_genomes()
    assert one.played == len(first.seen) > 0 and one.panel.names == names
    paths = arms.figure_paths(Path(fake_run) / arms.FIGURES_DIR)
    assert all(p.is_file() for p in paths.values()) and (Path(fake_run) / arms.CACHE_NAME).is_file()
    stamps = {k: p.stat().st_mtime_ns for k, p in paths.items()}
    two = analyze(fake_run, config=CONFIG, evaluator=SerialEvaluator(second))
    assert len(second.seen) == two.played == 0 and two.to_dict() == one.to_dict()
    assert {k: p.stat().st_mtime_ns for k, p in paths.items()} == stamps
    thinned = Recorder()
    analyze(fake_run, every=2, config=CONFIG, evaluator=SerialEvaluator(thinned), figures=False)
    assert thinned.seen == []  # generations 0 and 2 were already played


def test_panel_scores_are_the_mean_against_the_examples(fake_run):
    result = analyze(fake_run, config=CONFIG, evaluator=SerialEvaluator(fake_task), figures=False)
    from bestiary.evolution.run import open_run

    run = open_run(fake_run)
    _, members = panel_genomes()
    champion = run.best(1, 1)
    expected = sum(even_fitness(champion, m) for m in members) / len(members)
    assert result.panel.scores[1][1] == pytest.approx(expected)


def test_analyses_need_two_species(tmp_path):
    config = RunConfig(species=1, population=4, generations=1, seed=1, pattern="all-vs-all", contest=CONFIG)
    run = evolve(config, tmp_path / "one", evaluator=SerialEvaluator(fake_task))
    with pytest.raises(ValueError, match="only 1"):
        analyze(run, evaluator=SerialEvaluator(fake_task))
