"""Bradley–Terry ratings: the fit, its standard errors, and bad input."""

import math

import numpy as np
import pytest

from bestiary.analysis.rating import ELO_PER_LOGIT, bradley_terry, elo


def test_two_creatures_three_wins_in_four_fit_the_odds_and_the_fisher_error():
    # With a flat prior the maximum-likelihood difference is log(3 / 1); its error sqrt(1 / (n p (1 - p))).
    t, se = bradley_terry([[0, 3], [1, 0]], [[0, 4], [4, 0]], prior=1e6)
    assert t[0] - t[1] == pytest.approx(math.log(3.0), abs=1e-6)
    assert t.sum() == pytest.approx(0.0, abs=1e-9)
    p = 0.75
    assert 2 * se[0] == pytest.approx(math.sqrt(1.0 / (4 * p * (1 - p))), rel=1e-4)


def test_a_creature_that_beats_everyone_ranks_first_with_a_finite_rating():
    points = np.array([[0, 4, 4, 4], [0, 0, 3, 2], [0, 1, 0, 2], [0, 2, 2, 0]], dtype=float)
    games = points + points.T
    t, se = bradley_terry(points, games)
    assert np.argmax(t) == 0 and np.isfinite(t).all() and np.isfinite(se).all()
    assert list(np.argsort(-t)) == [0, 1, 3, 2]  # 1 scored 5, 3 scored 4, 2 scored 3


def test_a_symmetric_matrix_gives_equal_ratings():
    games = np.full((4, 4), 6.0) - 6.0 * np.eye(4)
    t, se = bradley_terry(games / 2, games)  # every pair split evenly (or all draws)
    assert np.allclose(t, 0.0) and np.allclose(se, se[0])


def test_more_contests_shrink_the_error():
    _, few = bradley_terry([[0, 3], [1, 0]], [[0, 4], [4, 0]])
    _, many = bradley_terry([[0, 30], [10, 0]], [[0, 40], [40, 0]])
    assert many[0] < few[0] / 2


def test_inconsistent_points_are_refused():
    with pytest.raises(ValueError, match=r"points\[i\]\[j\] \+ points\[j\]\[i\]"):
        bradley_terry([[0, 3], [3, 0]], [[0, 4], [4, 0]])
    with pytest.raises(ValueError, match="square"):
        bradley_terry([[0, 1, 2]], [[0, 1, 2]])


def test_elo_scale():
    assert elo([math.log(10.0)])[0] == pytest.approx(400.0) and pytest.approx(173.7178, rel=1e-6) == ELO_PER_LOGIT
