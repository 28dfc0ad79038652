"""Energies and the work of honest forces: the two sides of the guards' energy balance.

`energy` is the world's mechanical energy, and each creature's kinetic and potential energy, as
MuJoCo counts them (world.guards: bodies from cvel, motor rotors from armature, gravity); `work`
books, after each step, the work every honest force did on each creature over it (motors,
passive forces, joint damping, constraints). world.guard_checks compares the two.

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import numba

from bestiary.world.mjdata import point_velocity
from bestiary.world.tables import (
    _B_CVEL,
    _B_QCON,
    _B_QDMP,
    _B_QFRC,
    _B_QPAS,
    _B_QVEL,
    _B_SUBCOM,
    _B_XIMAT,
    _B_XIPOS,
    _DT,
    _F_ARMATURE,
    _F_BINERTIA,
    _F_BMASS,
    _F_DAMPING,
    _GRAVITY_NOW,
    _K_V0,
    _K_V1,
    _KCOLS,
    _NBODY,
    _NCRE,
    _NOTHER,
    _O_CRE,
    _O_OTHER,
    _O_OWNER,
    _O_ROOTID,
    _S_CWORK,
    _S_KIN,
    _S_MOTOR,
    _S_POT,
    _S_WORK,
)  # fmt: skip


@numba.njit(nogil=True, inline="always")
def _body_energy(buf, v, x, r, c, mass, inertia, i0):
    """(kinetic, height * mass) of one body from mjData arrays in the flat view `buf`.

    v: offset of its cvel (angular, then linear velocity at the tree's centre of mass c);
    x: its centre of mass (xipos); r: its inertia frame (ximat, row-major); inertia[i0:i0+3]:
    its principal moments.
    """
    wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
    dx, dy, dz = buf[x] - buf[c], buf[x + 1] - buf[c + 1], buf[x + 2] - buf[c + 2]
    vx, vy, vz = point_velocity(buf, v, dx, dy, dz)
    # angular velocity in the inertia frame: R^T w
    lx = buf[r] * wx + buf[r + 3] * wy + buf[r + 6] * wz
    ly = buf[r + 1] * wx + buf[r + 4] * wy + buf[r + 7] * wz
    lz = buf[r + 2] * wx + buf[r + 5] * wy + buf[r + 8] * wz
    kinetic = 0.5 * mass * (vx * vx + vy * vy + vz * vz) + 0.5 * (
        inertia[i0] * lx * lx + inertia[i0 + 1] * ly * ly + inertia[i0 + 2] * lz * lz
    )
    return kinetic, mass * buf[x + 2]


@numba.njit(nogil=True)
def energy(buf, I, F, S):
    """The world's mechanical energy, J; each creature's kinetic and potential into S.

    Kinetic: bodies (cvel) and motor rotors (armature, qvel); potential: gravity."""
    n_cre = I[_NCRE]
    cvel, xipos, ximat, subcom = I[_B_CVEL], I[_B_XIPOS], I[_B_XIMAT], I[_B_SUBCOM]
    owner, rootid, bmass, binertia = I[_O_OWNER], I[_O_ROOTID], I[_F_BMASS], I[_F_BINERTIA]
    kin, pot = I[_S_KIN], I[_S_POT]
    g = F[_GRAVITY_NOW]
    for c in range(n_cre):
        S[kin + c] = 0.0
        S[pot + c] = 0.0
    total = 0.0
    # motor rotors (armature): 1/2 a qdot^2 per hinge
    cre, qvel, armature = I[_O_CRE], I[_B_QVEL], I[_F_ARMATURE]
    for c in range(n_cre):
        row = cre + _KCOLS * c
        for i in range(I[row + _K_V0] + 6, I[row + _K_V1]):
            k = 0.5 * F[armature + i] * buf[qvel + i] * buf[qvel + i]
            S[kin + c] += k
            total += k
    for b in range(1, I[_NBODY]):
        k, mz = _body_energy(buf, cvel + 6 * b, xipos + 3 * b, ximat + 9 * b,
                                   subcom + 3 * I[rootid + b], F[bmass + b], F, binertia + 3 * b)  # fmt: skip
        total += k + g * mz
        c = I[owner + b]
        if c >= 0:
            S[kin + c] += k
            S[pot + c] += g * mz
    return total


@numba.njit(nogil=True)
def start_velocities(buf, I, vel):
    """Before mj_step2: the velocities at the step's start (each creature's, and the other
    moving bodies'), for `work`."""
    cre, qvel, other = I[_O_CRE], I[_B_QVEL], I[_O_OTHER]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        for i in range(I[row + _K_V0], I[row + _K_V1]):
            vel[i] = buf[qvel + i]
    for k in range(I[_NOTHER]):
        i = I[other + k]
        vel[i] = buf[qvel + i]


@numba.njit(nogil=True)
def work(buf, I, F, S, vel):
    """After mj_step2: the work of every honest force over the step just taken (the energy
    balance's budget, module docstring of guards), per creature: motors, passive forces, joint
    damping as the implicit integrator applies it (-b v at the new velocity) and constraints
    (contacts, joint limits). Applied forces (qfrc_applied, xfrc_applied) are not honest
    sources and are left out: an energy leak through them is what the guard finds.

    Each DOF's forces are credited at the step's mean velocity (u + v) / 2, u from
    `start_velocities`: the semi-implicit step changes 1/2 v.M v (M the step's mass matrix) by
    exactly that work, less the work of the bias forces (gravity, Coriolis), so the balance has
    no slack. What it still shows of an honest creature is the integrator's own energy error,
    from M(q) and the bias forces changing within the step (benchmarks/PHYSICS.md, section 2).
    Crediting at the new velocity v instead gains 1/2 (v - u).M(v - u) a step: slack that hid a
    lift of 1.05 x weight for seconds (physics versions 2 to 5)."""
    cre, qvel, act, qpas, qdmp, qcon = I[_O_CRE], I[_B_QVEL], I[_B_QFRC], I[_B_QPAS], I[_B_QDMP], I[_B_QCON]
    work, motor, cwork, damping, dt = I[_S_WORK], I[_S_MOTOR], I[_S_CWORK], I[_F_DAMPING], F[_DT]
    n_cre = I[_NCRE]
    for c in range(n_cre):
        row = cre + _KCOLS * c
        v0, v1 = I[row + _K_V0], I[row + _K_V1]
        total, motors, constraints = 0.0, 0.0, 0.0
        for i in range(v0, v1):
            v = buf[qvel + i]
            w = 0.5 * (vel[i] + v)
            m = buf[act + i] * w
            motors += m
            constraints += buf[qcon + i] * w
            total += m + (buf[qpas + i] - buf[qdmp + i] - F[damping + i] * v) * w
        S[work + c] += (total + constraints) * dt
        S[motor + c] += motors * dt
        S[cwork + c] += constraints * dt
    other, constraints = I[_O_OTHER], 0.0
    for k in range(I[_NOTHER]):
        i = I[other + k]
        constraints += buf[qcon + i] * 0.5 * (vel[i] + buf[qvel + i])
    S[cwork + n_cre] += constraints * dt
