"""Guards against numerical blow-ups and energy leaks (paper §6: evolution exploits every leak).

The checks run inside the compiled per-step call of world.sensors (which holds their compiled
code, so that numba's cache never goes stale across modules); an offending creature is
disqualified with the reason and nothing is reset or raised.

Every step, per creature: qpos and qvel finite; the root's linear speed below `max_speed`; the
root's spin and every joint rate below `max_spin`.

Every `interval` steps:
- kinetic energy per unit mass below `max_kinetic`;
- relaxation (passive): the creature's mechanical energy (kinetic + gravitational) never
  exceeds its value at the start by more than `passive_tolerance` per unit mass;
- contest: the energy balance. Motors are the only source of energy, so the world's
  mechanical energy (creatures and cube) may not exceed its start plus the work the motors
  have done (sum over steps of torque . joint velocity . dt) by more than
  `balance_tolerance` J per kg of moving mass plus `balance_fraction` of the absolute motor
  work. The culprit is the creature whose own energy gain exceeds its own motors' work most.

MuJoCo's warning counters (bad qacc etc.) are checked by the compiled loop after every
mj_step1 and mj_step2; a raised warning stops the phase (`warning_reason` names it).

Energies as MuJoCo counts them: kinetic 1/2 m v^2 + 1/2 w.I w of each body (from cvel) plus
1/2 a qdot^2 of each motor rotor (armature), potential m g z of each body's centre of mass;
constraint (contact, joint limit) energy is not counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

# Per-creature guard bits
NON_FINITE = 1
TOO_FAST = 2
TOO_SPINNING = 4
TOO_ENERGETIC = 8
ENERGY_LEAK = 16
PASSIVE_LEAK = 32

_REASONS = {
    NON_FINITE: "non-finite state",
    TOO_FAST: "absurd speed",
    TOO_SPINNING: "absurd angular speed",
    TOO_ENERGETIC: "absurd kinetic energy",
    ENERGY_LEAK: "energy leak (gained more energy than its motors supplied)",
    PASSIVE_LEAK: "energy leak (passive creature gained energy)",
}


def reason(bits: int) -> str:
    """The disqualification reason of non-zero guard bits (the first that is set)."""
    for bit, text in _REASONS.items():
        if bits & bit:
            return text
    raise ValueError(f"bits: {bits} holds no guard bit")


@dataclass(frozen=True)
class GuardConfig:
    """Guard thresholds (SI units) and how often the slower checks run.

    max_speed (m/s): the root's linear speed; free fall from 10 m reaches 14 m/s.
    max_spin (rad/s): the root's spin and every joint rate; motors alone top out at
        build.MAX_JOINT_SPEED = 20 rad/s.
    max_kinetic (J/kg): kinetic energy per unit mass of a creature (an rms speed of 30 m/s).
    passive_tolerance (J/kg): relaxation energy slack (1 mm of height is 0.0098 J/kg).
    balance_tolerance (J/kg) and balance_fraction: contest energy-balance slack.
    interval (steps): how often the slower checks run.
    """

    max_speed: float = 50.0
    max_spin: float = 500.0
    max_kinetic: float = 450.0
    passive_tolerance: float = 0.05
    balance_tolerance: float = 1.0
    balance_fraction: float = 0.0
    interval: int = 25


def warning_reason(data: mujoco.MjData) -> tuple[str, int, int] | None:
    """MuJoCo's first raised warning as (reason, warning kind, lastinfo), or None."""
    counts = data.warning.number
    if counts.any():
        kind = int(np.flatnonzero(counts)[0])
        return f"MuJoCo warning {mujoco.mjtWarning(kind).name}", kind, int(data.warning.lastinfo[kind])
    return None


# warnings whose lastinfo is the offending DOF
DOF_WARNINGS = (
    int(mujoco.mjtWarning.mjWARN_BADQACC),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
)
