"""Batch evaluation for other optimizers: genomes in, one number each out, on any evaluator.

    import bestiary
    from bestiary.compute import ProcessEvaluator

    fitness = bestiary.evaluate(genomes, task="walk")                 # here, one after another
    with ProcessEvaluator(workers=4) as pool:                         # or a process pool,
        fitness = bestiary.evaluate(genomes, task="swim", evaluator=pool)
    # or a Ray cluster: bestiary.cluster.RayEvaluator(address=...) (docs/guide/ray.md)

Each genome plays the task's solo trial (`bestiary.solo(genome, config)`: walk, swim, the cube
alone, jump, follow) as one `compute.Match` job of the evaluator, so the values are the same bit
for bit whichever evaluator ran them, in whatever order (bestiary.compute). What comes back per
genome (`value`):

- "fitness" (the default): the task's fitness, >= 0 and more is better, 0 for a creature that
  cannot develop, is not viable or is disqualified: what evolution selects on, a total order any
  maximiser can use (walk and swim: the distance travelled, m; the cube alone: the fitness against
  the phantom opponent, in [0, 2], 1 for ending where falling over would);
- "score": the task's score in its unit (`tasks.get(task).score_kind`; the cube: distance to the
  cube, less is better), inf for a creature that was not scored;
- "result": the whole `ContestResult`.

The evaluator is not closed here: the caller made it and keeps it for the next batch (a process
pool keeps its workers, and each worker its preparations of the genomes it has seen). Wrap it in
`compute.CachingEvaluator` to answer a genome seen before without simulating it again.
`bestiary.genome.weights` turns a genome's brain weights into a vector and back, for optimizers
of numbers (examples/optimize_brain.py: a (1 + lambda) evolution strategy on them).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Literal

from bestiary.compute import Evaluator, Match, ProgressCallback, SerialEvaluator
from bestiary.genome import io
from bestiary.genome.model import Genome
from bestiary.trial import ContestConfig

__all__ = ["VALUES", "evaluate"]

VALUES = ("fitness", "score", "result")


def evaluate(genomes: Sequence[Genome | str | os.PathLike[str]], task: str | None = None, *,
             config: ContestConfig | None = None, evaluator: Evaluator | None = None,
             value: Literal["fitness", "score", "result"] = "fitness",
             progress: ProgressCallback | None = None) -> list[Any]:  # fmt: skip
    """One value per genome (module docstring), in the genomes' order.

    genomes: Genomes, genome files or "example:NAME"; task: the trial's task (None: `config.task`,
    else "walk"); config: the trial (ContestConfig(), its task replaced by `task`); evaluator:
    any `compute.Evaluator` (None: a `SerialEvaluator` in this process); progress(done, total)
    after each finished trial.
    """
    if value not in VALUES:
        raise ValueError(f"value: {value!r} is not one of {', '.join(VALUES)}")
    task = task if task is not None else (config.task if config is not None else "walk")
    config = replace(config if config is not None else ContestConfig(), task=task)
    jobs = [Match(g if isinstance(g, Genome) else io.load(g), None, config) for g in genomes]
    results = (evaluator if evaluator is not None else SerialEvaluator()).evaluate(jobs, progress)
    if value == "result":
        return list(results)
    if value == "score":
        return [float(r.distance[0]) for r in results]
    return [float(r.fitness[0]) for r in results]
