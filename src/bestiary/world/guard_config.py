"""The guards' thresholds (`GuardConfig`; what they guard: world.guards), apart from MuJoCo so
that a trial's configuration (bestiary.trial) loads without it."""

from __future__ import annotations

from dataclasses import dataclass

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
