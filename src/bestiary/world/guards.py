"""Guards against numerical blow-ups and energy leaks (paper §6: evolution exploits every leak).

This module says what the guards are; their records (name, reason, thresholds: the bits come
from their order) and thresholds (`GuardConfig`) are at home in world.guard_config, free of MuJoCo. Their compiled code is
world.guard_checks (energies in world.energy), run inside the loop of world.loop every step; an
offending creature is disqualified with the reason and nothing is reset or raised.

Every step, per creature: qpos and qvel finite; the root's linear speed, and the speed of every
part's fastest corner, below `max_speed` (a part faster than that could pass through the cube);
the root's spin and every joint rate below `max_spin`.

Every `interval` steps:
- kinetic energy per unit mass below `max_kinetic`;
- relaxation (passive): the creature's mechanical energy (kinetic + gravitational) never
  exceeds its value at the start plus the work of the honest forces on it (passive forces,
  joint damping, constraints; as in the contest's balance below) by more than
  `passive_tolerance` per unit mass. A start pose with a part pressed into the ground or a
  joint past its soft limit holds spring energy that those constraints give back (physics
  version 10; before, such creatures were disqualified);
- contest: the energy balance, per creature. Its mechanical energy may not rise above its
  start plus the work of every honest force on it (motors, passive forces, joint damping as the
  implicit integrator applies it, constraints: contacts and joint limits; world.energy `work`)
  by more than `balance_tolerance` J per kg of its own mass (plus `balance_fraction` of its
  motors' work per kg, 0 by default), measured from the balance's lowest value so far: an
  earlier loss must not hide a later gain. Each force is credited with the work the step
  really did (world.energy `work`), so what the balance shows beyond it is the integrator's own
  energy error, and energy from any other source. The first is kept within
  `integrator_drift` by the energy projection (world.drift), so the balance catches the
  others. Applied forces (xfrc_applied, qfrc_applied) are no honest source: energy through
  them is a leak;
- contest: the constraint audit. Contacts and joint limits are soft springs and dampers: they
  give back no more than they took, so their net work on a creature since the contest began
  (world.energy `work`) may not exceed `constraint_tolerance` J per kg while their net work on
  the whole world (both creatures and the cube) is as large. The world's total keeps an honest
  exchange apart: a creature shoved by its opponent gains through a contact what the opponent
  loses through it. The energy balance credits constraints as honest, so energy pumped through
  them (a motor chattering against the ground, a light limb hammering its joint limit) is this
  guard's to find;
- contest: held interpenetration. The same part deeper than `max_penetration` into the ground
  or the cube at two slow checks in a row. MuJoCo's contacts are soft: an impact sinks a part by
  up to v x 4 ms for a few steps, which is allowed, also when two parts of a pounding creature
  happen to be in impacts at the two checks; a part held that deep is not.

MuJoCo's warning counters (bad qacc etc.) are checked by the compiled loop after every step's
position and velocity stages and after mj_step2; a raised warning stops the phase
(`warning_reason` names it).

Energies as MuJoCo counts them: kinetic 1/2 m v^2 + 1/2 w.I w of each body (from cvel) plus
1/2 a qdot^2 of each motor rotor (armature), potential m g z of each body's centre of mass;
constraint (contact, joint limit) energy is not counted.
"""

from __future__ import annotations

import mujoco
import numpy as np

from bestiary.world.guard_config import BITS, BITS_PER_CREATURE, GUARDS, GuardConfig  # noqa: F401  (their home)

# Per-creature guard bits, from the table (world.guard_config.GUARDS); a new guard's check takes
# its bit as bit(name) and needs no line here
NON_FINITE = BITS["NON_FINITE"]
TOO_FAST = BITS["TOO_FAST"]
TOO_SPINNING = BITS["TOO_SPINNING"]
TOO_ENERGETIC = BITS["TOO_ENERGETIC"]
ENERGY_LEAK = BITS["ENERGY_LEAK"]
PASSIVE_LEAK = BITS["PASSIVE_LEAK"]
TOO_DEEP = BITS["TOO_DEEP"]
PUMPED = BITS["PUMPED"]

ALL_BITS = (1 << 2 * BITS_PER_CREATURE) - 1  # every guard bit of both creatures: `result & ALL_BITS`


def bit(name: str) -> int:
    """The bit of the guard named `name` in world.guard_config.GUARDS."""
    return BITS[name]


def reason(bits: int) -> str:
    """The disqualification reason of non-zero guard bits (the first that is set)."""
    for guard in GUARDS:
        if bits & BITS[guard.name]:
            return guard.reason
    raise ValueError(f"bits: {bits} holds no guard bit")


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


def inertia(model: mujoco.MjModel, data: mujoco.MjData, creature) -> np.ndarray:
    """A creature's inertia tensor about its centre of mass, kg m^2 (from the current
    kinematics): turns an angular-momentum change into a spin change, for momentum audits.
    `creature` is a world.build.CreatureIndex."""
    com = data.subtree_com[creature.root]
    total = np.zeros((3, 3))
    for b in creature.bodies:
        r = data.xipos[b] - com
        rot = data.ximat[b].reshape(3, 3)
        total += rot @ np.diag(model.body_inertia[b]) @ rot.T + model.body_mass[b] * (r @ r * np.eye(3) - np.outer(r, r))
    return total
