"""Declared bounds of configuration fields, and the one check that reads them.

Every frozen configuration dataclass (ContestConfig, GuardConfig, RunConfig, MutationConfig,
RandomSize) declares the legal values of its fields where it declares the fields, with
`bounded(default, low, high, ...)`, and calls `enforce(self)` from `__post_init__`. `problems`
returns every bad field as a (field, message) pair, e.g. ("seconds", "-1.0 is outside (0, 600]"),
so a caller names the field in its own words (a CLI option, a TOML key) without parsing text.
Nested configurations check themselves when they are built; a containing one reports their
problems under "outer.inner" (`nested`).

This module knows nothing of the rest of the package: every layer may use it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

Problem = tuple[str, str]  # (field, what is wrong with its value)


@dataclass(frozen=True)
class Bound:
    """The legal values of a field: a number in [low, high] (either end open, either end None
    for unbounded), an integer if `integer`, None too if `optional`; with `pair`, an inclusive
    (min, max) pair of such numbers with min <= max."""

    low: float | None = None
    high: float | None = None
    integer: bool = False
    open_low: bool = False
    open_high: bool = False
    optional: bool = False
    pair: bool = False

    def interval(self) -> str:
        def show(x: float) -> str:
            return str(int(x)) if self.integer else f"{x:g}"

        low = "-inf" if self.low is None else show(self.low)
        high = "inf" if self.high is None else show(self.high)
        return f"{'(' if self.open_low else '['}{low}, {high}{')' if self.open_high else ']'}"

    def inside(self, value: float) -> bool:
        if self.low is not None and (value < self.low or (self.open_low and value == self.low)):
            return False
        return self.high is None or not (value > self.high or (self.open_high and value == self.high))

    def problem(self, value: Any) -> str | None:
        """What is wrong with `value` (None: it is legal)."""
        if value is None and self.optional:
            return None
        if self.pair:
            if not (isinstance(value, (tuple, list)) and len(value) == 2 and all(map(self._is_number, value))):
                return f"expected (min, max) {'integers' if self.integer else 'numbers'}, got {value!r}"
            lo, hi = value
            if not (self.inside(lo) and self.inside(hi) and lo <= hi):
                low, high = self.interval()[1:-1].split(", ")
                return f"({lo}, {hi}) must satisfy {low} <= min <= max <= {high}"
            return None
        if not self._is_number(value):
            return f"expected {'None or ' if self.optional else ''}{self._kind()}, got {value!r}"
        if not self.inside(value):
            return f"{value!r} is outside {self.interval()}"
        return None

    def _kind(self) -> str:
        return "an integer" if self.integer else "a number"

    def _is_number(self, value: Any) -> bool:
        if isinstance(value, bool):
            return False
        if self.integer:
            return isinstance(value, int) or (hasattr(value, "dtype") and getattr(value.dtype, "kind", "") in "iu")
        return isinstance(value, (int, float)) and math.isfinite(value)


def bounded(default: Any, low: float | None = None, high: float | None = None, **kind: Any) -> Any:
    """A dataclass field with a default and its legal values (the keywords of `Bound`)."""
    bound = Bound(low, high, **kind)
    if isinstance(default, (list, tuple)):
        return dataclasses.field(default=tuple(default), metadata={"bound": bound})
    return dataclasses.field(default=default, metadata={"bound": bound})


def bound_of(cls: type, name: str) -> Bound:
    """The declared bound of field `name` of dataclass `cls`."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f.metadata["bound"]
    raise KeyError(name)


def problems(config: Any) -> list[Problem]:
    """Every field of a configuration outside its declared bound, in field order."""
    out = []
    for f in dataclasses.fields(config):
        bound = f.metadata.get("bound")
        if bound is not None:
            message = bound.problem(getattr(config, f.name))
            if message:
                out.append((f.name, message))
    return out


def nested(name: str, value: Any, cls: type) -> list[Problem]:
    """Problems of a nested configuration field: not an instance of `cls` at all (a built one
    has checked itself)."""
    if isinstance(value, cls):
        return []
    return [(name, f"expected a {cls.__name__}, got {value!r}")]


class Invalid(ValueError):
    """A configuration with bad fields; `problems` lists them as (field, message) pairs."""

    def __init__(self, found: Iterable[Problem]) -> None:
        self.problems = list(found)
        super().__init__("; ".join(f"{name}: {message}" if name else message for name, message in self.problems))

    def within(self, prefix: str) -> Invalid:
        """The same problems, their fields under `prefix` ("contest" -> "contest.seconds")."""
        return Invalid((f"{prefix}.{name}", message) for name, message in self.problems)


def enforce(config: Any, extra: Iterable[Problem] = ()) -> None:
    """Raise Invalid with every problem of `config` (declared bounds, then `extra`), if any."""
    found = problems(config) + list(extra)
    if found:
        raise Invalid(found)


def normalise_pairs(config: Any) -> None:
    """Store every (min, max) pair field of a frozen dataclass as a tuple of ints (after `enforce`)."""
    for f in dataclasses.fields(config):
        bound = f.metadata.get("bound")
        if bound is not None and bound.pair:
            object.__setattr__(config, f.name, tuple(int(v) for v in getattr(config, f.name)))
