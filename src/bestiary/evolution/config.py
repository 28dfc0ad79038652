"""The configuration of an evolution run, and its TOML form.

A run is a function of its `RunConfig` (and nothing else but `workers`, which changes speed,
never results). The TOML file has the top-level keys of RunConfig and three tables passed to
the lower layers: `[contest]` (ContestConfig, except `max_cost`, which is `contest_max_cost`
here), `[mutation]` (MutationConfig) and `[random]` (RandomSize of initial genomes). A run
directory keeps the fully resolved configuration in `config.toml`.

The defaults are the paper's settings (all vs. best, survival 1/5, 40/30/30 reproduction,
8-second contests) on a smaller run: two species of 30 for 20 generations instead of 300 for
100. That run (`make run`; the README says how long it takes) shows evolution happening: in the
reference run (seed 0) each species' best distance to the cube fell from about 1 m to about
0.25 m, with the lead changing hands between the species as in the paper's Figure 8.

Every bad value is a `ConfigError` naming the key, the value and what is allowed, e.g.
"population: 1 is outside [2, 10000]"; unknown keys are errors too.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields, replace
from enum import Enum
from pathlib import Path
from typing import Any

import tomli_w

from bestiary import checks, tasks
from bestiary.checks import bounded
from bestiary.cluster import ClusterConfig
from bestiary.evolution.mutate import MutationConfig
from bestiary.evolution.patterns import RULES, Pattern
from bestiary.genome.io import is_example
from bestiary.genome.random import RandomSize
from bestiary.trial import ContestConfig


class ConfigError(checks.Invalid):
    """A bad run configuration: `problems` lists every problem as (key, message), `errors` as
    "key: message" lines."""

    def __init__(self, errors: Iterable[checks.Problem | str] | str) -> None:
        items = [errors] if isinstance(errors, str) else list(errors)
        super().__init__(e if isinstance(e, tuple) else _as_problem(e) for e in items)

    @property
    def errors(self) -> list[str]:
        return [f"{name}: {message}" if name else message for name, message in self.problems]


def _as_problem(text: str) -> checks.Problem:
    """("key", "message") of a "key: message" line; ("", text) when it names no key."""
    key, sep, message = text.partition(": ")
    return (key, message) if sep and " " not in key else ("", text)


@dataclass(frozen=True)
class RunConfig:
    """Everything that determines an evolution run.

    species, population: how many species and the fixed size of each (individuals compete only
        against other species when there are several).
    generations: generations to evaluate (numbered 0 to generations - 1).
    task: what a trial asks (bestiary.tasks: "cube", "walk", "swim", "jump", "follow"); all but the cube take one
        creature, so they need pattern "solo" (each individual alone) and one species.
    pattern: competition pattern (see `patterns`); opponents: k for "k-random" (at most the
        possible opponents: population - 1 with one species, else the other species' members).
    hall_of_fame: K, 0 for none: every member also meets K champions drawn (seeded) from the
        best of the other species' earlier generations (Rosin & Belew; see `patterns`), counted
        for the member only; hall_of_fame_only: instead of the pattern's opponents, from
        generation 1 on (generation 0 has no hall and plays the pattern).
    survival: the fraction that survives each generation (§7; the paper used 1/5).
    asexual, crossover, graft: chances of each way of making a child (sum 1; paper 40/30/30).
    seed: the run's random seed.
    initial_rounds: at most this many evaluation rounds of generation 0 redraw zero-fitness
        individuals until enough have positive fitness to survive.
    straggler_fraction: the slowest (by deterministic contest cost) fraction of a generation's
        contests is cut, giving their counted sides zero fitness (§7.3).
    contest_max_cost: a per-contest work budget (ContestConfig.max_cost); None for no budget.
    workers: worker processes, 0 for one per CPU; changes speed only, never results.
    seed_genomes: genome files; the i-th seeds species i (an empty string leaves it random).
    contest, mutation, random: passed to the contest, mutation and random-genome code
        (children of matings are mutated at the reduced rate mutation.mating_scale).
    cluster: None evaluates on the local process pool; a ClusterConfig (TOML table [cluster])
        on a Ray cluster (`bestiary.cluster`), where `workers` does not apply.
    """

    species: int = bounded(2, 1, 16, integer=True)
    population: int = bounded(30, 2, 10000, integer=True)
    generations: int = bounded(20, 1, 1_000_000, integer=True)
    task: str = tasks.DEFAULT
    pattern: Pattern = Pattern.ALL_VS_BEST  # a string naming one is converted
    opponents: int = bounded(3, 1, 100, integer=True)
    hall_of_fame: int = bounded(0, 0, 100, integer=True)
    hall_of_fame_only: bool = False
    survival: float = bounded(0.2, 0.0, 1.0, open_low=True, open_high=True)
    asexual: float = bounded(0.4, 0.0, 1.0)
    crossover: float = bounded(0.3, 0.0, 1.0)
    graft: float = bounded(0.3, 0.0, 1.0)
    seed: int = bounded(0, 0, 2**63 - 1, integer=True)
    initial_rounds: int = bounded(20, 1, 1000, integer=True)
    straggler_fraction: float = bounded(0.02, 0.0, 0.5)
    contest_max_cost: int | None = bounded(None, 1, 2**62, integer=True, optional=True)
    workers: int = bounded(0, 0, 1024, integer=True)
    seed_genomes: tuple[str, ...] = ()
    contest: ContestConfig = field(default_factory=ContestConfig)
    mutation: MutationConfig = field(default_factory=MutationConfig)
    random: RandomSize = field(default_factory=RandomSize)
    cluster: ClusterConfig | None = None

    def __post_init__(self) -> None:
        if isinstance(self.pattern, str) and self.pattern in _PATTERNS:
            object.__setattr__(self, "pattern", Pattern(self.pattern))
        found = checks.problems(self) + _rules(self)
        if found:
            raise ConfigError(found)

    @property
    def ratios(self) -> tuple[float, float, float]:
        """Chances of asexual, crossover and graft."""
        return (self.asexual, self.crossover, self.graft)

    @property
    def contest_config(self) -> ContestConfig:
        """The ContestConfig every contest of the run uses (with the cost budget and the task)."""
        return replace(self.contest, max_cost=self.contest_max_cost, task=self.task)


_PATTERNS = tuple(p.value for p in Pattern)


def _rules(c: RunConfig) -> list[checks.Problem]:
    """The checks that relate fields, beyond each field's declared bound."""
    errors: list[checks.Problem] = []
    bad = {name for name, _ in checks.problems(c)}
    if not bad & {"asexual", "crossover", "graft"} and abs(sum(c.ratios) - 1) > 1e-9:
        errors.append(("asexual + crossover + graft", f"{sum(c.ratios):g}, must be 1"))
    if not isinstance(c.pattern, Pattern):
        errors.append(("pattern", f"{c.pattern!r} is not one of {', '.join(_PATTERNS)}"))
    elif "species" not in bad and (problem := RULES[c.pattern].species_problem(c.pattern, c.species)):
        errors.append(("pattern", problem))
    elif problem := tasks.problem(c.task, RULES[c.pattern].creatures):
        hint = f" (pattern '{c.pattern}' pairs two; use pattern = \"solo\")" if c.task in tasks.NAMES else ""
        errors.append(("task", problem + hint))
    elif c.pattern is Pattern.K_RANDOM and not bad & {"species", "population", "opponents"}:
        possible = c.population - 1 if c.species == 1 else (c.species - 1) * c.population
        if c.opponents > possible:
            among = "population - 1, with one species" if c.species == 1 else "the members of the other species"
            errors.append(("opponents", f"{c.opponents} is outside [1, {possible}] (k-random: at most the "
                           f"possible opponents of an individual, {among})"))
    if not isinstance(c.hall_of_fame_only, bool):
        errors.append(("hall_of_fame_only", f"expected true or false, got {c.hall_of_fame_only!r}"))
    elif c.hall_of_fame_only and "hall_of_fame" not in bad and c.hall_of_fame == 0:
        errors.append(("hall_of_fame_only", "true needs hall_of_fame >= 1 (else nobody is met)"))
    if ("hall_of_fame" not in bad and c.hall_of_fame and isinstance(c.pattern, Pattern)
            and RULES[c.pattern].creatures == 1):
        errors.append(("hall_of_fame", f"{c.hall_of_fame} is outside [0, 0] with pattern '{c.pattern}' "
                       "(its trials meet nobody)"))
    if not isinstance(c.seed_genomes, tuple) or not all(isinstance(p, str) for p in c.seed_genomes):
        errors.append(("seed_genomes", f"expected a list of file names, got {c.seed_genomes!r}"))
    elif "species" not in bad and len(c.seed_genomes) > c.species:
        errors.append(("seed_genomes", f"{len(c.seed_genomes)} files for {c.species} species "
                       "(at most one per species)"))
    for name, cls in (("contest", ContestConfig), ("mutation", MutationConfig), ("random", RandomSize)):
        errors += checks.nested(name, getattr(c, name), cls)
    if c.cluster is not None:
        errors += checks.nested("cluster", c.cluster, ClusterConfig)
    return errors


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_real(value: object) -> bool:
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value))


# --- plain data and TOML ---

_TABLES = ("contest", "mutation", "random")
_NOT_IN_CONTEST = {"max_cost": "contest_max_cost", "task": "task"}  # ContestConfig fields set elsewhere


_DEFAULT = RunConfig()


def to_dict(config: RunConfig) -> dict[str, Any]:
    """The configuration as TOML-ready plain data (None values left out, tuples as lists)."""
    data = _plain(config)
    for key in _NOT_IN_CONTEST:
        data["contest"].pop(key, None)
    return data


def dumps(config: RunConfig) -> str:
    """The fully resolved configuration as TOML text."""
    # tomli_w puts every array element on a line of its own; arrays of scalars read better on one.
    return _ONE_LINE_ARRAY.sub(lambda m: "[" + ", ".join(x.strip().rstrip(",") for x in
                                                         m.group(1).splitlines()) + "]",
                               tomli_w.dumps(to_dict(config)))


_ONE_LINE_ARRAY = re.compile(r"\[\n((?: +[^\n\[\]{}]+,\n)+)\]")


def from_dict(data: Mapping[str, Any], base: Path | None = None) -> RunConfig:
    """A RunConfig from plain data (as read from TOML); missing keys take their defaults.

    Relative seed-genome paths are resolved against `base` when given.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"expected a table of settings, got {data!r}")
    errors: list[str] = []
    names = {f.name for f in fields(RunConfig)}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            errors.append(_unknown(key, key, names))
        elif key in _TABLES or key == "cluster":
            if key == "contest":
                value = _guards_nested(value)
            built = _table(getattr(_DEFAULT, key) or ClusterConfig(), value, key, errors)
            if built is not None:
                kwargs[key] = built
        elif key == "seed_genomes":
            if isinstance(value, (list, tuple)) and all(isinstance(p, str) for p in value):
                kwargs[key] = tuple(str(base / p) if base is not None and p and not Path(p).is_absolute()
                                    and not is_example(p) else p for p in value)
            else:
                errors.append(f"seed_genomes: expected a list of file names, got {value!r}")
        else:
            kwargs[key] = value
    try:
        config = RunConfig(**kwargs)
    except ConfigError as e:
        errors += e.errors
    if errors:
        raise ConfigError(errors)
    return config


def loads(text: str, base: Path | None = None, name: str = "config") -> RunConfig:
    """Parse TOML text into a RunConfig."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{name}: not valid TOML: {e}") from None
    return from_dict(data, base)


def read(path: str | Path) -> dict[str, Any]:
    """The settings a TOML configuration file holds, as plain data, before defaults or checks
    (a UTF-8 byte-order mark at its start, as some editors write, is allowed)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: cannot read: {e}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None


def load(path: str | Path) -> RunConfig:
    """Read a TOML configuration file; relative seed-genome paths are relative to the file."""
    path = Path(path)
    return from_dict(read(path), path.parent.resolve())


def save(config: RunConfig, path: str | Path) -> None:
    """Write the configuration as TOML."""
    Path(path).write_text(dumps(config), encoding="utf-8")


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)
                if getattr(value, f.name) is not None}
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    return value


def _table(base: Any, value: Any, prefix: str, errors: list[str]) -> Any:
    """`base` (a dataclass instance) with the settings of a TOML table, checking keys and value
    types against base's; the class's own checks (ValueError) are reported under `prefix`."""
    if not isinstance(value, Mapping):
        errors.append(f"{prefix}: expected a table, got {value!r}")
        return None
    hidden = _NOT_IN_CONTEST if prefix == "contest" else {}
    known = [f.name for f in fields(base) if f.name not in hidden]
    kwargs: dict[str, Any] = {}
    ok = True
    for key, item in value.items():
        path = f"{prefix}.{key}"
        if key in hidden:
            errors.append(f"{path}: set it as the top-level key {hidden[key]}")
            ok = False
        elif key not in known:
            errors.append(_unknown(path, key, known))
            ok = False
        else:
            converted = _convert(item, getattr(base, key), path, errors)
            if converted is _BAD:
                ok = False
            else:
                kwargs[key] = converted
    if not ok:
        return None
    try:
        return replace(base, **kwargs)
    except checks.Invalid as e:
        errors += [f"{name}: {message}" for name, message in e.within(prefix).problems]
        return None
    except (ValueError, TypeError) as e:
        errors.append(f"{prefix}: {e}")
        return None


_BAD = object()

# Before the guards had a table of their own ([contest.guard]), their thresholds were keys of
# [contest]; run directories written then still say so.
_LEGACY_GUARD_KEYS = {"max_speed": "max_speed", "max_spin": "max_spin", "max_kinetic": "max_kinetic",
                      "passive_tolerance": "passive_tolerance", "balance_tolerance": "balance_tolerance",
                      "balance_fraction": "balance_fraction", "guard_interval": "interval"}


def _guards_nested(table: Any) -> Any:
    """A [contest] table with any legacy guard keys moved into its `guard` table."""
    if not isinstance(table, Mapping) or not _LEGACY_GUARD_KEYS.keys() & table.keys():
        return table
    out = {k: v for k, v in table.items() if k not in _LEGACY_GUARD_KEYS}
    guard = dict(out.get("guard", {})) if isinstance(out.get("guard", {}), Mapping) else out["guard"]
    if isinstance(guard, dict):
        guard.update({_LEGACY_GUARD_KEYS[k]: v for k, v in table.items() if k in _LEGACY_GUARD_KEYS})
    out["guard"] = guard
    return out


def _unknown(path: str, key: str, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(key, list(known), n=1)
    hint = f"did you mean {close[0]}?" if close else f"known: {', '.join(sorted(known))}"
    return f"{path}: unknown key ({hint})"


def _convert(item: Any, reference: Any, path: str, errors: list[str]) -> Any:
    """Check a TOML value against the type of its default and convert it (lists to tuples)."""
    if reference is None:
        return tuple(item) if isinstance(item, list) else item
    if isinstance(reference, Enum):
        try:
            return type(reference)(item)
        except ValueError:
            allowed = ", ".join(str(m.value) for m in type(reference))
            errors.append(f"{path}: {item!r} is not one of {allowed}")
            return _BAD
    if dataclasses.is_dataclass(reference):
        built = _table(reference, item, path, errors)
        return _BAD if built is None else built
    if isinstance(reference, bool):
        ok = isinstance(item, bool)
    elif isinstance(reference, int):
        ok = _is_int(item)
    elif isinstance(reference, float):
        ok = _is_real(item)
        item = float(item) if ok else item
    elif isinstance(reference, tuple):
        ok = isinstance(item, list)
        item = tuple(tuple(x) if isinstance(x, list) else x for x in item) if ok else item
    elif isinstance(reference, str):
        ok = isinstance(item, str)
    else:
        ok = True
    if not ok:
        errors.append(f"{path}: expected {_kind(reference)}, got {item!r}")
        return _BAD
    return item


def _kind(reference: Any) -> str:
    if isinstance(reference, bool):
        return "true or false"
    if isinstance(reference, int):
        return "an integer"
    if isinstance(reference, float):
        return "a number"
    if isinstance(reference, tuple):
        return "a list"
    return "a string"
