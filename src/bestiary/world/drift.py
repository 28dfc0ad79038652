"""Energy projection (physics version 7): the integrator's own energy error is removed, not kept.

MuJoCo's semi-implicit Euler step changes 1/2 v.M v exactly by the work of the step's forces
at its mean velocity, but M(q) and the bias forces change within the step, and that error
R = 1/2 v.(M1 - M0).v + dPE - dt bias.(u + v)/2 is energy from nowhere: up to tens of J/kg over
a contest for a creature whipping its limbs (benchmarks/PHYSICS.md, section 2). Evolution would
harvest it, and the energy balance could not tell it from a lift.

So each creature's drift, its energy change less what the step's forces did, whoever applied
them, is booked every step (`book`: from MuJoCo's own mass matrix and bias forces, so it owes
nothing to how the balance credits honest forces), and every step before the guards (`correct`) a drift
more than `GuardConfig.integrator_drift` J/kg above its lowest value so far is taken back out of
the creature's internal motion: its velocities relative to the rigid motion with its momenta are
scaled down. Linear and angular momentum stay exactly as they were. Energy from outside the
integrator (an applied force, a credit that is wrong) is not drift: the balance still sees it.
The correction runs every step (the energies cost about 0.5 % of a step): the error comes in
bursts of up to 2 J/kg in 75 ms, the slow checks' interval.

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import numba

from bestiary.world.energy import energy
from bestiary.world.mjdata import call4
from bestiary.world.momentum import momenta, solve3
from bestiary.world.tables import (
    _B_QBIAS,
    _B_QPOS,
    _B_QVEL,
    _B_SUBCOM,
    _B_XMAT,
    _B_XPOS,
    _DRIFT,
    _DT,
    _F_CMASS,
    _K_Q0,
    _K_Q1,
    _K_ROOT,
    _K_V0,
    _K_V1,
    _KCOLS,
    _NCRE,
    _NV,
    _O_CRE,
    _OUTSIDE,
    _PROJECT,
    _S_INTEG,
    _S_KIN,
    _S_MOM,
    _S_OWN0,
    _S_POT,
    _S_SHED,
    _S_XLOW,
)  # fmt: skip

# the least a correction may scale internal velocities by (what is left waits for the next check)
_MIN_SCALE2 = 0.25


@numba.njit(nogil=True)
def book(mulM, model, data, buf, I, F, S, vel):
    """After mj_step2: add to each creature's _S_INTEG the energy change the step's update of
    the velocities implies, 1/2 v.M0 v - 1/2 u.M0 u + dt bias.(u + v)/2 (M0 and bias those the
    step used; u in vel[:nv] from world.energy.start_velocities, vel[nv:3nv] scratch): the work
    of every force on it, applied ones included."""
    nv = I[_NV]
    qvel, bias, dt = I[_B_QVEL], I[_B_QBIAS], F[_DT]
    cre = I[_O_CRE]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        for i in range(I[row + _K_V0], I[row + _K_V1]):
            vel[nv + i] = buf[qvel + i] - vel[i]
    base = vel.ctypes.data
    call4(mulM, model, data, base + 16 * nv, base + 8 * nv)
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        total = 0.0
        for i in range(I[row + _K_V0], I[row + _K_V1]):
            total += 0.5 * (vel[i] + buf[qvel + i]) * (vel[2 * nv + i] + dt * buf[bias + i])
        S[I[_S_INTEG] + c] += total


@numba.njit(nogil=True)
def correct(buf, I, F, S, tmp, step):
    """Every step after the first, before the guards: take each creature's drift beyond
    `integrator_drift` J/kg above its lowest so far out of its internal motion. Before the guards,
    so that the energy balance never sees a burst of the integrator's error that this step takes
    back (after them, a burst falling on a slow check's step could disqualify an honest
    creature: 1 of 1,000 oscillator-driven creatures at 4 ms). Step 0 is the phase's start, whose
    energies the slow check books first."""
    if step == 0 or I[_PROJECT] & 2 == 0 or S[_OUTSIDE] != 0.0:
        return
    energy(buf, I, F, S)
    kin, pot, own0, integ, low, cmass = I[_S_KIN], I[_S_POT], I[_S_OWN0], I[_S_INTEG], I[_S_XLOW], I[_F_CMASS]
    for c in range(I[_NCRE]):
        mass = F[cmass + c]
        drift = (S[kin + c] + S[pot + c] - S[own0 + c] - S[integ + c]) / mass
        S[low + c] = min(S[low + c], drift)
        if drift - S[low + c] > F[_DRIFT]:
            shed(buf, I, F, S, c, (drift - S[low + c]) * mass, tmp)


@numba.njit(nogil=True)
def keep(buf, I, S, vel, check):
    """At the end of a call of the loop (check False): keep each creature's qpos and qvel in
    vel[3nv:]. At the start of a call that continues a phase (check True): if a creature's state
    is not what the last call left, something outside the loop changed it (a test's invisible
    hand), and the drift no longer measures the integrator alone: the projection stops for the
    phase (S[_OUTSIDE]), and the energy balance sees all of it."""
    nv = I[_NV]
    cre = I[_O_CRE]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        for at, first, last, field in ((4 * nv, I[row + _K_Q0], I[row + _K_Q1], I[_B_QPOS]),
                                       (3 * nv, I[row + _K_V0], I[row + _K_V1], I[_B_QVEL])):  # fmt: skip
            for i in range(first, last):
                if not check:
                    vel[at + i] = buf[field + i]
                elif vel[at + i] != buf[field + i]:
                    S[_OUTSIDE] = 1.0


@numba.njit(nogil=True)
def shed(buf, I, F, S, c, joules, tmp):
    """Remove up to `joules` of creature c's kinetic energy from its internal motion, keeping its
    linear and angular momentum; the energy removed (J) is added to its _S_SHED.

    Reads the bodies' velocities (cvel, and _S_KIN from them) of the position stage for the
    internal energy and writes qvel (its momenta are the momentum projection's reference when
    that is on), before MuJoCo's velocity stage, which computes everything else from them
    (world.loop._stages)."""
    momenta(buf, I, F, c, tmp)
    mass = F[I[_F_CMASS] + c]
    a, b_, c_, d, e, f = tmp[6], tmp[7], tmp[8], tmp[10], tmp[11], tmp[14]
    det = a * (d * f - e * e) - b_ * (b_ * f - e * c_) + c_ * (b_ * e - d * c_)
    if det <= 1e-300:
        return
    # the rigid motion with momenta (P, L): w = Ic^-1 L, and its kinetic energy
    px, py, pz, lx, ly, lz = tmp[0], tmp[1], tmp[2], tmp[3], tmp[4], tmp[5]
    wx, wy, wz = solve3(a, b_, c_, d, e, f, det, lx, ly, lz)
    rigid = 0.5 * (px * px + py * py + pz * pz) / mass + 0.5 * (lx * wx + ly * wy + lz * wz)
    internal = S[I[_S_KIN] + c] - rigid
    if internal <= 0.0:
        return
    s2 = max(1.0 - joules / internal, _MIN_SCALE2)
    s = s2**0.5
    if I[_PROJECT] & 1:
        ref = I[_S_MOM] + 9 * c
        px, py, pz, lx, ly, lz = S[ref], S[ref + 1], S[ref + 2], S[ref + 3], S[ref + 4], S[ref + 5]
        wx, wy, wz = solve3(a, b_, c_, d, e, f, det, lx, ly, lz)
    row = I[_O_CRE] + _KCOLS * c
    root, v0, v1 = I[row + _K_ROOT], I[_B_QVEL] + I[row + _K_V0], I[_B_QVEL] + I[row + _K_V1]
    x, r, cx = I[_B_XPOS] + 3 * root, I[_B_XMAT] + 9 * root, I[_B_SUBCOM] + 3 * root
    dx, dy, dz = buf[cx] - buf[x], buf[cx + 1] - buf[x + 1], buf[cx + 2] - buf[x + 2]
    # the free joint's coordinates of that rigid motion: its origin's velocity (world frame),
    # then w in the root's frame
    rig0 = px / mass - (wy * dz - wz * dy)
    rig1 = py / mass - (wz * dx - wx * dz)
    rig2 = pz / mass - (wx * dy - wy * dx)
    rig3 = buf[r] * wx + buf[r + 3] * wy + buf[r + 6] * wz
    rig4 = buf[r + 1] * wx + buf[r + 4] * wy + buf[r + 7] * wz
    rig5 = buf[r + 2] * wx + buf[r + 5] * wy + buf[r + 8] * wz
    buf[v0] = rig0 + s * (buf[v0] - rig0)
    buf[v0 + 1] = rig1 + s * (buf[v0 + 1] - rig1)
    buf[v0 + 2] = rig2 + s * (buf[v0 + 2] - rig2)
    buf[v0 + 3] = rig3 + s * (buf[v0 + 3] - rig3)
    buf[v0 + 4] = rig4 + s * (buf[v0 + 4] - rig4)
    buf[v0 + 5] = rig5 + s * (buf[v0 + 5] - rig5)
    for i in range(v0 + 6, v1):
        buf[i] *= s
    S[I[_S_SHED] + c] += (1.0 - s2) * internal
