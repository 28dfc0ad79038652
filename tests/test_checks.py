"""checks: declared bounds, the (field, message) pairs, and every configuration using them."""

from __future__ import annotations

import dataclasses

import pytest

from bestiary import checks
from bestiary.checks import Bound, bounded
from bestiary.contest import ContestConfig
from bestiary.evolution import config as config_io
from bestiary.evolution.config import RunConfig
from bestiary.evolution.mutate import MutationConfig
from bestiary.genome.random import RandomSize
from bestiary.world.guards import GuardConfig


@dataclasses.dataclass(frozen=True)
class _Demo:
    count: int = bounded(3, 1, 10, integer=True)
    share: float = bounded(0.5, 0.0, 1.0, open_high=True)
    budget: int | None = bounded(None, 0, None, integer=True, optional=True)
    span: tuple[int, int] = bounded((1, 2), 0, 5, integer=True, pair=True)
    free: str = "not checked"

    def __post_init__(self) -> None:
        checks.enforce(self)


@pytest.mark.parametrize(("bound", "value", "message"), [
    (Bound(1, 10, integer=True), 0, "0 is outside [1, 10]"),
    (Bound(1, 10, integer=True), 2.0, "expected an integer, got 2.0"),
    (Bound(1, 10, integer=True), True, "expected an integer, got True"),
    (Bound(0.0, 1.0, open_low=True), 0.0, "0.0 is outside (0, 1]"),
    (Bound(0.0, 1.0), float("nan"), "expected a number, got nan"),
    (Bound(0, None, integer=True, optional=True), -1, "-1 is outside [0, inf]"),
    (Bound(0, 5, integer=True, pair=True), (3, 2), "(3, 2) must satisfy 0 <= min <= max <= 5"),
    (Bound(0, 5, integer=True, pair=True), 3, "expected (min, max) integers, got 3"),
])
def test_a_bound_says_what_is_wrong(bound: Bound, value: object, message: str) -> None:
    assert bound.problem(value) == message


@pytest.mark.parametrize(("bound", "value"), [
    (Bound(1, 10, integer=True), 10), (Bound(0.0, 1.0, open_high=True), 0.0),
    (Bound(0, None, integer=True, optional=True), None), (Bound(0, 5, integer=True, pair=True), (2, 2)),
])
def test_legal_values_pass(bound: Bound, value: object) -> None:
    assert bound.problem(value) is None


def test_every_bad_field_is_named_in_field_order() -> None:
    with pytest.raises(checks.Invalid) as e:
        _Demo(count=0, share=1.0, budget=-2, span=(4, 1), free=3)  # type: ignore[arg-type]
    assert [name for name, _ in e.value.problems] == ["count", "share", "budget", "span"]
    assert str(e.value).startswith("count: 0 is outside [1, 10]; share: 1.0 is outside [0, 1)")
    assert e.value.within("demo").problems[0] == ("demo.count", "0 is outside [1, 10]")


@pytest.mark.parametrize(("make", "field"), [
    (lambda: ContestConfig(timestep=1.0), "timestep"),
    (lambda: GuardConfig(max_speed=0.0), "max_speed"),
    (lambda: MutationConfig(weight=-1.0), "weight"),
    (lambda: RandomSize(nodes=(0, 1)), "nodes"),
    (lambda: RunConfig(population=1), "population"),
    (lambda: RunConfig(asexual=0.5), "asexual + crossover + graft"),
])
def test_every_configuration_reports_through_the_same_helper(make, field: str) -> None:
    with pytest.raises(checks.Invalid) as e:
        make()
    assert e.value.problems[0][0] == field


def test_guard_thresholds_live_in_their_own_table_and_legacy_keys_still_load() -> None:
    config = config_io.loads("[contest.guard]\nbalance_tolerance = 0.5\n")
    assert config.contest.guard.balance_tolerance == 0.5
    assert "[contest.guard]" in config_io.dumps(config)
    # run directories written before the [contest.guard] table kept the thresholds in [contest]
    legacy = config_io.loads("[contest]\nseconds = 2.0\nbalance_tolerance = 0.5\nguard_interval = 10\n")
    assert legacy.contest == ContestConfig(seconds=2.0, guard=GuardConfig(balance_tolerance=0.5, interval=10))
    with pytest.raises(config_io.ConfigError, match=r"contest\.guard\.interval: 0 is outside \[1, 1000\]"):
        config_io.loads("[contest.guard]\ninterval = 0\n")
