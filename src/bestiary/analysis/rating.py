"""Ratings from a tournament's full result matrix: Bradley–Terry with standard errors.

The model: creature i beats creature j with probability 1 / (1 + exp(-(t_i - t_j))), t the
strengths in log-odds. A draw counts half a win to each side. The strengths maximise the
log-likelihood of every contest played plus a weak Gaussian prior t ~ N(0, prior²) (the
penalty sum(t²) / (2 prior²)): without it a creature that wins every contest would have an
infinite strength. With the prior the fit is unique and its mean is exactly 0. It is found by
Newton's method on that concave objective.

Standard errors come from the Fisher information at the fit (the negative Hessian: the
Laplacian of the weights n_ij p_ij (1 - p_ij), plus 1 / prior² on the diagonal). Its inverse is
the (Laplace-approximation) covariance of the strengths; projected onto strengths relative to
the field's mean (the model sees only differences), the square roots of its diagonal are the
errors. With a flat prior this is the pseudo-inverse of the information: two creatures after n
contests won with probability p get sqrt(1 / (n p (1 - p))) on their difference.

`elo` turns log-odds into Elo points (400 points = 10 to 1 odds), the scale tables print.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

PRIOR = 2.0  # log-odds: a strength beyond about ±4 needs many decisive contests
ELO_PER_LOGIT = 400.0 / math.log(10.0)


def bradley_terry(points: ArrayLike, games: ArrayLike, prior: float = PRIOR,
                  tolerance: float = 1e-10, iterations: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Strengths (log-odds, mean 0) and their standard errors.

    points[i][j]: what i scored against j (1 a win, 1/2 a draw); games[i][j]: contests between
    them, symmetric, so that points[i][j] + points[j][i] == games[i][j]. ValueError if not.
    """
    s = np.asarray(points, dtype=float)
    n = np.asarray(games, dtype=float)
    if s.ndim != 2 or s.shape[0] != s.shape[1] or s.shape != n.shape:
        raise ValueError("points and games must be square matrices of the same size")
    if not (np.allclose(n, n.T) and np.allclose(s + s.T, n) and (s >= 0).all()):
        raise ValueError("points[i][j] + points[j][i] must equal games[i][j] (symmetric, non-negative)")
    if not prior > 0:
        raise ValueError(f"prior: {prior!r} must be positive")
    size = len(s)
    precision = 1.0 / prior**2
    wins = s.sum(axis=1)
    t = np.zeros(size)
    for _ in range(iterations):
        p = 1.0 / (1.0 + np.exp(-(t[:, None] - t[None, :])))
        gradient = wins - (n * p).sum(axis=1) - precision * t
        info = _information(n, p, precision)
        step = np.linalg.solve(info, gradient)
        t += step
        if np.abs(step).max() < tolerance:
            break
    p = 1.0 / (1.0 + np.exp(-(t[:, None] - t[None, :])))
    centre = np.eye(size) - 1.0 / size  # the errors of strengths relative to the field's mean
    covariance = centre @ np.linalg.inv(_information(n, p, precision)) @ centre
    return t, np.sqrt(np.clip(np.diag(covariance), 0.0, None))


def _information(n: np.ndarray, p: np.ndarray, precision: float) -> np.ndarray:
    """The negative Hessian of the penalised log-likelihood."""
    w = n * p * (1.0 - p)
    np.fill_diagonal(w, 0.0)
    return np.diag(w.sum(axis=1) + precision) - w


def elo(logits: ArrayLike) -> np.ndarray:
    """Log-odds strengths (or their errors) in Elo points."""
    return np.asarray(logits, dtype=float) * ELO_PER_LOGIT
