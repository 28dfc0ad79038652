"""The guards as records (`GUARDS`: name, reason, thresholds; bits come from their order) and
their thresholds (`GuardConfig`), apart from MuJoCo so that a trial's configuration
(bestiary.trial) loads without it. What each guard checks: world.guards.

Adding a guard touches two files: a record at the end of `GUARDS` here (with a GuardConfig field
for each new threshold), and its check in world.guard_checks, which takes its bit as
`guards.bit(name)` and each threshold's slot in the float table as `tables.threshold(field)`.
The bits are built when this module loads: a guard past the budget (`BITS_PER_CREATURE`), a name
given twice or a threshold GuardConfig lacks is an error then.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

from bestiary import checks
from bestiary.checks import bounded


@dataclass(frozen=True)
class GuardConfig:
    """Guard thresholds (SI units) and how often the slower checks run.

    max_speed (m/s): the root's linear speed; free fall from 10 m reaches 14 m/s.
    max_spin (rad/s): the root's spin and every joint rate; motors alone top out at
        build.MAX_JOINT_SPEED = 10 rad/s.
    max_kinetic (J/kg): kinetic energy per unit mass of a creature (an rms speed of 30 m/s).
    passive_tolerance (J/kg): relaxation energy slack beyond the honest forces' work (1 mm of
        height is 0.0098 J/kg; honest creatures collapsing onto the ground reach 0.051:
        benchmarks/PHYSICS.md, section 2, "Relaxation's passive guard").
    balance_tolerance (J/kg) and balance_fraction: contest energy-balance slack (the integrator's
        own energy error, which the balance of honest creatures would show, is kept within
        integrator_drift by world.drift; a lift of 1.05 x weight adds about 2.5 J/kg a second:
        benchmarks/PHYSICS.md, section 2).
    integrator_drift (J/kg): how much of the integrator's own energy error a creature keeps; more
        is taken back out of its internal motion at each slow check (world.drift). Below
        balance_tolerance, so that the balance never sees it.
    constraint_tolerance (J/kg): how much net work contacts and joint limits may do on a creature
        since the contest began while the world's constraints together do as much: they give
        back no more than they took, so more is energy pumped through them (world.guards;
        benchmarks/PHYSICS.md, "Convergence").
    max_penetration (m): how deep a part may be in the ground or the cube at two slow checks in a
        row (impacts sink deeper for a few steps; held loads stay within 7 mm: benchmarks/PHYSICS.md).
    interval (brain updates): how often the slower checks run (every 25 updates of 4 ms: 0.1 s
        of simulated time, whatever the physics step).
    """

    max_speed: float = bounded(50.0, 1e-3, 1e6)
    max_spin: float = bounded(500.0, 1e-3, 1e6)
    max_kinetic: float = bounded(450.0, 1e-3, 1e9)
    passive_tolerance: float = bounded(0.1, 0.0, 1e6)
    balance_tolerance: float = bounded(2.0, 0.0, 1e6)
    balance_fraction: float = bounded(0.0, 0.0, 1.0)
    integrator_drift: float = bounded(0.5, 0.0, 1e6)
    constraint_tolerance: float = bounded(2.0, 0.0, 1e6)
    max_penetration: float = bounded(0.02, 0.0, 10.0)
    interval: int = bounded(25, 1, 1000, integer=True)

    def __post_init__(self) -> None:
        checks.enforce(self)


BITS_PER_CREATURE = 8  # a loop result holds creature c's guard bits at bits 8c..8c+7


@dataclass(frozen=True)
class Guard:
    """One guard: `name` (its bit's constant, e.g. world.guards.PUMPED), the `reason` a creature
    it disqualifies gets, and the GuardConfig fields its check reads."""

    name: str
    reason: str
    thresholds: tuple[str, ...] = ()


# In bit order: a creature's first set bit names its reason. The slow checks' interval (every
# `interval` brain updates) paces several of them.
GUARDS: tuple[Guard, ...] = (
    Guard("NON_FINITE", "non-finite state"),
    Guard("TOO_FAST", "absurd speed", ("max_speed",)),
    Guard("TOO_SPINNING", "absurd angular speed", ("max_spin",)),
    Guard("TOO_ENERGETIC", "absurd kinetic energy", ("max_kinetic",)),
    Guard("ENERGY_LEAK", "energy leak (gained more energy than its motors supplied)",
          ("balance_tolerance", "balance_fraction")),
    Guard("PASSIVE_LEAK", "energy leak (passive creature gained energy)", ("passive_tolerance",)),
    Guard("TOO_DEEP", "held interpenetration (a part stayed deeper than max_penetration in the ground or the cube)",
          ("max_penetration",)),
    Guard("PUMPED", "energy pumped through contacts or joint limits", ("constraint_tolerance",)),
)


def guard_bits(table: Sequence[Guard]) -> dict[str, int]:
    """Each guard's bit (1, 2, 4, ... in table order), checking the table: ValueError for a guard
    past the BITS_PER_CREATURE budget, a name given twice, or a threshold that is no GuardConfig
    field."""
    if len(table) > BITS_PER_CREATURE:
        raise ValueError(f"GUARDS: {len(table)} guards, but a loop result holds {BITS_PER_CREATURE} bits a "
                         f"creature (BITS_PER_CREATURE); {table[BITS_PER_CREATURE].name} does not fit")
    known = {f.name for f in fields(GuardConfig)}
    names: dict[str, int] = {}
    for k, guard in enumerate(table):
        if guard.name in names:
            raise ValueError(f"GUARDS[{k}]: the name {guard.name} is given twice")
        missing = [t for t in guard.thresholds if t not in known]
        if missing:
            raise ValueError(f"GUARDS[{k}] ({guard.name}): {missing[0]} is no GuardConfig field")
        names[guard.name] = 1 << k
    return names


BITS = guard_bits(GUARDS)
