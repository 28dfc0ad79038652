"""What benchmarks/evolve.py and benchmarks/progress.py share: run options and their RunConfig."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

from bestiary.evolution.config import RunConfig


def add_run_options(parser: argparse.ArgumentParser, population: int, generations: int) -> None:
    """--species, --population, --generations, --seconds and --workers."""
    parser.add_argument("--species", type=int, default=2)
    parser.add_argument("--population", type=int, default=population)
    parser.add_argument("--generations", type=int, default=generations)
    parser.add_argument("--seconds", type=float, default=8.0, help="simulated seconds per contest")
    parser.add_argument("--workers", type=int, default=0, help="0: one per CPU")


def run_config(args: argparse.Namespace, seed: int, **options: Any) -> RunConfig:
    """The RunConfig of the options of `add_run_options` (and `options`), with this seed."""
    config = RunConfig(species=args.species, population=args.population, generations=args.generations,
                       seed=seed, workers=args.workers, **options)
    return replace(config, contest=replace(config.contest, seconds=args.seconds))
