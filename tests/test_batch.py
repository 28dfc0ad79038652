"""Batch evaluation for other optimizers (issue 28 item 4, bestiary.batch): the values are the
solo trials' own, in the genomes' order, the same bit for bit on every evaluator (serial, process
pool, Ray); brain weights as a vector and back (bestiary.genome.weights); and the example
optimizer (examples/optimize_brain.py) at a tiny size."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bestiary
from bestiary.compute import ProcessEvaluator, SerialEvaluator
from bestiary.contest import ContestConfig, solo
from bestiary.genome.weights import brain_weights, with_brain_weights

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data"
SHORT = ContestConfig(seconds=1.5)
GENOMES = ["example:worm", "example:legs_many", str(DATA / "pumper.json"), "example:reacher"]


def test_values_are_the_solo_trials_in_order():
    genomes = [bestiary.load_genome(g) for g in GENOMES]
    for task in ("walk", "swim", "cube"):
        config = ContestConfig(task=task, seconds=SHORT.seconds)
        expected = [solo(g, config) for g in genomes]
        assert bestiary.evaluate(GENOMES, task, config=SHORT) == [r.fitness[0] for r in expected]
        assert bestiary.evaluate(genomes, config=config, value="score") == [r.distance[0] for r in expected]
        assert bestiary.evaluate(genomes[:1], task, config=SHORT, value="result") == expected[:1]
    assert bestiary.evaluate([], "walk") == []
    progress: list[tuple[int, int]] = []
    bestiary.evaluate(GENOMES[:2], "walk", config=SHORT, progress=lambda d, t: progress.append((d, t)))
    assert progress == [(1, 2), (2, 2)]


def test_disqualified_and_default_task():
    [fit], [score] = (bestiary.evaluate([DATA / "pumper.json"], config=ContestConfig(task="swim"), value=v)
                      for v in ("fitness", "score"))
    assert fit == 0.0 and score == math.inf
    # no task, no config: walking
    assert bestiary.evaluate(["example:worm"], config=None) == [solo(bestiary.load_genome("example:worm"),
                                                                     ContestConfig(task="walk")).fitness[0]]
    with pytest.raises(ValueError, match="value: 'best'"):
        bestiary.evaluate(GENOMES, "walk", value="best")  # type: ignore[arg-type]


def test_a_process_pool_gives_the_same_values():
    serial = bestiary.evaluate(GENOMES, "swim", config=SHORT, evaluator=SerialEvaluator())
    with ProcessEvaluator(workers=2) as pool:
        assert bestiary.evaluate(GENOMES, "swim", config=SHORT, evaluator=pool) == serial
        assert bestiary.evaluate(GENOMES[::-1], "swim", config=SHORT, evaluator=pool) == serial[::-1]


@pytest.mark.xdist_group("ray")
def test_ray_gives_the_same_values():
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    ray = pytest.importorskip("ray")
    from bestiary.cluster import RayEvaluator

    serial = bestiary.evaluate(GENOMES, "cube", config=SHORT)
    started = not ray.is_initialized()
    if started:
        ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
                 object_store_memory=100 * 2**20, logging_level="ERROR", log_to_driver=False)
    try:
        evaluator = RayEvaluator()
        try:
            assert bestiary.evaluate(GENOMES, "cube", config=SHORT, evaluator=evaluator) == serial
        finally:
            evaluator.close()
    finally:
        if started:
            ray.shutdown()


def test_brain_weights_round_trip_and_clamp():
    g = bestiary.load_genome("example:legs_mirrored")
    w = brain_weights(g)
    n_inputs = sum(len(n.inputs) for node in g.nodes for n in node.neurons) + sum(len(node.effectors) for node in g.nodes)
    assert w.dtype == np.float64 and w.size == n_inputs + sum(len(n.inputs) for n in g.global_neurons) == 7
    assert with_brain_weights(g, w) == g
    shifted = with_brain_weights(g, w + 100.0)
    assert np.all(brain_weights(shifted) == 10.0)  # clamped to the legal range
    assert bestiary.validate(shifted) == []
    assert shifted.nodes[0].dimensions == g.nodes[0].dimensions
    changed = with_brain_weights(g, -w)
    assert np.array_equal(brain_weights(changed), -w)
    assert bestiary.evaluate([changed], "walk", config=SHORT, value="score") != bestiary.evaluate(
        [g], "walk", config=SHORT, value="score")
    with pytest.raises(ValueError, match=f"weights: 3 values for a genome of {w.size}"):
        with_brain_weights(g, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="nan is not a finite number"):
        with_brain_weights(g, np.full(w.size, np.nan))


def test_the_example_optimizer_runs_and_keeps_its_best(tmp_path):
    out = tmp_path / "best.json"
    run = subprocess.run([sys.executable, str(ROOT / "examples" / "optimize_brain.py"), "--generations", "3",
                          "--offspring", "2", "--seconds", "1", "--seed", "4", "--out", str(out)],
                         capture_output=True, text=True, timeout=600, cwd=tmp_path)  # fmt: skip
    assert run.returncode == 0, run.stderr
    lines = run.stdout.strip().splitlines()
    assert len(lines) == 4 and lines[0].startswith("start") and lines[-1].startswith("gen 2")
    best = [float(re.search(r"fitness (\S+)", line).group(1)) for line in lines]
    assert best == sorted(best)  # elitism: never worse
    saved = bestiary.load_genome(out)
    [again] = bestiary.evaluate([saved], "walk", config=ContestConfig(seconds=1.0))
    assert f"{again:.4f}" == f"{best[-1]:.4f}"  # the saved genome is the best printed
