"""What the benchmark scripts share: run options and their RunConfig; a run evolved, or reused."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from bestiary.evolution.config import RunConfig
from bestiary.evolution.run import Progress, Run, evolve, open_run, resume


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


class Dots(Progress):
    """A dot on standard error per generation."""

    def generation(self, metrics: dict) -> None:
        print(".", end="", file=sys.stderr, flush=True)


def evolved(config: RunConfig, out: Path) -> tuple[Run, bool]:
    """The run of `config` at `out`: evolved there, or resumed if incomplete, or reused as it
    is if complete; (run, whether it was complete already). Another configuration there is an
    error (SystemExit, one line)."""
    if not (out / "run.db").exists():
        return evolve(config, out, progress=Dots()), False
    run = open_run(out)
    if run.config != replace(config, workers=run.config.workers):
        raise SystemExit(f"error: {out} holds another configuration; choose another --out")
    if run.complete:
        return run, True
    return resume(out, progress=Dots()), False


def delegate(flag: str, module: str) -> bool:
    """Run the helper `module`'s main with the rest of the command line when `flag` is the first
    argument (a maintained benchmark answering a related question under one script); True if so."""
    if sys.argv[1:2] != [flag]:
        return False
    import importlib

    sys.argv = [f"{sys.argv[0]} {flag}", *sys.argv[2:]]
    importlib.import_module(module).main()
    return True


def add_delegated(parser: argparse.ArgumentParser, flag: str, what: str) -> None:
    """Show a delegated `flag` in --help (it is only understood as the first argument)."""
    parser.add_argument(flag, action="store_true", help=f"as the first argument: {what} instead (its own options follow)")
