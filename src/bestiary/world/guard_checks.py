"""The guards' compiled checks (world.guards says what they are and holds their thresholds).

`check` runs on the state after every step's position and velocity stages (world.loop._stages):
every step the motion bits of each creature (finite state, root speed and spin, every part's
fastest corner); every `GuardConfig.interval` brain updates, outside REPEL, `_slow_checks`:
kinetic energy, the passive energy guard and rest (PASSIVE), the energy balance, the
constraint audit, held interpenetration and stillness (ACTIVE). MuJoCo's warning counters are read by the
loop itself (world.mjdata.warned).

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import numba
import numpy as np

from bestiary.world.energy import energy
from bestiary.world.guards import (
    ENERGY_LEAK,
    NON_FINITE,
    PASSIVE_LEAK,
    PUMPED,
    TOO_DEEP,
    TOO_ENERGETIC,
    TOO_FAST,
    TOO_SPINNING,
)
from bestiary.world.mjdata import point_velocity
from bestiary.world.tables import (
    _ANCHOR_STEP,
    _B_CVEL,
    _B_QPOS,
    _B_QVEL,
    _B_SUBCOM,
    _B_XMAT,
    _B_XPOS,
    _BALANCE,
    _C_DIST,
    _C_EXCLUDE,
    _C_GEOM,
    _CPEAK,
    _F_CMASS,
    _F_HALF,
    _F_REACH,
    _FRACTION,
    _INTERVAL,
    _K_Q0,
    _K_Q1,
    _K_V0,
    _K_V1,
    _KCOLS,
    _MAXDEPTH,
    _MAXKIN,
    _MAXSPEED,
    _MAXSPIN,
    _NCRE,
    _NPARTS,
    _O_CRE,
    _O_GEOMPART,
    _O_PARTS,
    _O_ROOTID,
    _P_BODY,
    _P_CRE,
    _PASSIVE,
    _PCOLS,
    _PEAK,
    _PUMP,
    _REST,
    _S_ANCHOR,
    _S_CWORK,
    _S_DEEP,
    _S_HELD,
    _S_KIN,
    _S_LOW,
    _S_MOTOR,
    _S_OWN0,
    _S_POT,
    _S_QUIET,
    _S_WORK,
    _SETTLE,
    _STILL,
    _STILL_STEPS,
    _SUBSTEPS,
    PASSIVE,
    REPEL,
    REST,
    STILL,
)  # fmt: skip


@numba.njit(nogil=True, inline="always")
def _motion_status(buf, q0, q1, v0, v1, max_speed, max_spin):
    """Guard bits of one creature: its qpos buf[q0:q1] and qvel buf[v0:v1], free joint first."""
    for i in range(q0, q1):
        if not np.isfinite(buf[i]):
            return NON_FINITE
    for i in range(v0, v1):
        if not np.isfinite(buf[i]):
            return NON_FINITE
    status = 0
    speed2 = buf[v0] * buf[v0] + buf[v0 + 1] * buf[v0 + 1] + buf[v0 + 2] * buf[v0 + 2]
    if speed2 > max_speed * max_speed:
        status |= TOO_FAST
    for i in range(v0 + 3, v1):
        if abs(buf[i]) > max_spin:
            status |= TOO_SPINNING
            break
    return status


@numba.njit(nogil=True)
def _displacement(buf, I, F, S, update):
    """Largest distance any box corner moved since the anchors; with `update`, re-anchor."""
    xpos, xmat, parts, half, anchor = I[_B_XPOS], I[_B_XMAT], I[_O_PARTS], I[_F_HALF], I[_S_ANCHOR]
    worst = 0.0
    for p in range(I[_NPARTS]):
        b = I[parts + _PCOLS * p + _P_BODY]
        x, r, h = xpos + 3 * b, xmat + 9 * b, half + 3 * p
        for k in range(8):
            sx = F[h] if k & 4 else -F[h]
            sy = F[h + 1] if k & 2 else -F[h + 1]
            sz = F[h + 2] if k & 1 else -F[h + 2]
            a = anchor + 24 * p + 3 * k
            d2 = 0.0
            for i in range(3):
                v = buf[x + i] + buf[r + 3 * i] * sx + buf[r + 3 * i + 1] * sy + buf[r + 3 * i + 2] * sz
                d2 += (v - S[a + i]) * (v - S[a + i])
                if update:
                    S[a + i] = v
            worst = max(worst, d2)
    return np.sqrt(worst)


@numba.njit(nogil=True)
def _depths(cf, ci, ncon, I, S):
    """Each part's deepest penetration into the ground or the cube in the current contacts, m,
    into S[_S_DEEP] (what the held-interpenetration guard reads)."""
    deep, geom_part, g_col = I[_S_DEEP], I[_O_GEOMPART], I[_C_GEOM]
    for p in range(I[_NPARTS]):
        S[deep + p] = 0.0
    for i in range(ncon):
        if ci[i, I[_C_EXCLUDE]] != 0:  # a contact MuJoCo does not turn into forces
            continue
        for side in range(2):
            g, other = ci[i, g_col + side], ci[i, g_col + 1 - side]
            if g < 0 or other < 0 or I[geom_part + other] >= 0:  # the other side is a part, not the ground or the cube
                continue
            p = I[geom_part + g]
            if p >= 0:
                S[deep + p] = max(S[deep + p], -cf[i, _C_DIST])


@numba.njit(nogil=True)
def _slow_checks(buf, cf, ci, ncon, I, F, S, mode, step):
    """Energy guards, rest and stillness; returns guard bits and flags."""
    status = 0
    n_cre = I[_NCRE]
    kin, pot, own0, work, motor, cmass = I[_S_KIN], I[_S_POT], I[_S_OWN0], I[_S_WORK], I[_S_MOTOR], I[_F_CMASS]
    low = I[_S_LOW]
    energy(buf, I, F, S)
    quiet = I[_S_QUIET]
    if step == 0:
        for c in range(n_cre):
            S[own0 + c] = S[kin + c] + S[pot + c]
            S[quiet + c] = 0.0
            S[low + c] = 0.0
        S[_ANCHOR_STEP] = 0.0
        S[_PEAK] = -np.inf
        _displacement(buf, I, F, S, True)
        return 0
    for c in range(n_cre):
        if S[kin + c] > F[_MAXKIN] * F[cmass + c]:
            status |= TOO_ENERGETIC << (8 * c)
    if mode == PASSIVE:
        resting = True
        for c in range(n_cre):
            # energy beyond the honest forces' work: a soft contact or joint limit pressed at the
            # start gives back the spring energy it holds, which is no leak
            gain = (S[kin + c] + S[pot + c] - S[own0 + c] - S[work + c]) / F[cmass + c]
            S[_PEAK] = max(S[_PEAK], gain)
            if gain > F[_PASSIVE]:
                status |= PASSIVE_LEAK << (8 * c)
            S[quiet + c] = S[quiet + c] + 1.0 if S[kin + c] < F[_REST] * F[cmass + c] else 0.0
            resting = resting and S[quiet + c] >= I[_SETTLE]
        if resting:
            status |= REST
        return status
    for c in range(n_cre):
        # the energy balance: what the creature gained beyond the work of the honest forces
        # acting on it (motors, damping, contacts, limits: `work`), per kg of its own mass
        surplus = (S[kin + c] + S[pot + c] - S[own0 + c] - S[work + c]) / F[cmass + c]
        # measured from its lowest value so far: the integrator's own energy error drifts both
        # ways, and an earlier loss must not hide a later gain
        S[low + c] = min(S[low + c], surplus)
        rise = surplus - S[low + c]
        S[_PEAK] = max(S[_PEAK], rise)
        if rise > F[_BALANCE] + F[_FRACTION] * abs(S[motor + c]) / F[cmass + c]:
            status |= ENERGY_LEAK << (8 * c)
    # the constraint audit (world.guards): the net work contacts and limits did on a creature so
    # far, while their net work on the whole world is as large
    cwork = I[_S_CWORK]
    world = S[cwork + n_cre]
    for c in range(n_cre):
        world += S[cwork + c]
    for c in range(n_cre):
        net = min(S[cwork + c], world) / F[cmass + c]
        S[_CPEAK] = max(S[_CPEAK], net)
        if net > F[_PUMP]:
            status |= PUMPED << (8 * c)
    # held interpenetration: one part deeper than max_penetration into the ground or the cube
    # at two slow checks in a row. By part: two parts each in a passing impact at the two
    # checks hold nothing.
    _depths(cf, ci, ncon, I, S)
    deep, held, parts = I[_S_DEEP], I[_S_HELD], I[_O_PARTS]
    for p in range(I[_NPARTS]):
        if S[deep + p] > F[_MAXDEPTH]:
            if S[held + p] > 0.0:
                status |= TOO_DEEP << (8 * I[parts + _PCOLS * p + _P_CRE])
            S[held + p] = 1.0
        else:
            S[held + p] = 0.0
    if _displacement(buf, I, F, S, False) > F[_STILL]:
        _displacement(buf, I, F, S, True)
        S[_ANCHOR_STEP] = step
    elif step - S[_ANCHOR_STEP] >= I[_STILL_STEPS]:
        status |= STILL
    return status


@numba.njit(nogil=True, inline="always")
def _part_speeds(buf, I, F):
    """TOO_FAST for each creature one of whose parts has a corner faster than max_speed: |v| at
    the box centre plus |w| times its half diagonal, a bound on every point of the box. Not only
    the root: a fast part would tunnel through the cube (benchmarks/PHYSICS.md, contacts)."""
    cvel, xpos, subcom, parts, reach, rootid = I[_B_CVEL], I[_B_XPOS], I[_B_SUBCOM], I[_O_PARTS], I[_F_REACH], I[_O_ROOTID]
    limit = F[_MAXSPEED]
    status = 0
    for p in range(I[_NPARTS]):
        row = parts + _PCOLS * p
        b = I[row + _P_BODY]
        v, x, c = cvel + 6 * b, xpos + 3 * b, subcom + 3 * I[rootid + b]
        wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
        rx, ry, rz = buf[x] - buf[c], buf[x + 1] - buf[c + 1], buf[x + 2] - buf[c + 2]
        vx, vy, vz = point_velocity(buf, v, rx, ry, rz)
        if np.sqrt(vx * vx + vy * vy + vz * vz) + np.sqrt(wx * wx + wy * wy + wz * wz) * F[reach + p] > limit:
            status |= TOO_FAST << (8 * I[row + _P_CRE])
    return status


@numba.njit(nogil=True)
def check(buf, cf, ci, ncon, I, F, S, mode, step):
    """Guards on the current state (after the step's position and velocity stages); guard bits
    and flags. The slow checks run every `interval` brain updates (`interval` x `_SUBSTEPS`
    physics steps), so that their period in simulated time does not depend on the timestep."""
    status = 0
    cre, qpos, qvel = I[_O_CRE], I[_B_QPOS], I[_B_QVEL]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        v0, v1 = qvel + I[row + _K_V0], qvel + I[row + _K_V1]
        bits = _motion_status(buf, qpos + I[row + _K_Q0], qpos + I[row + _K_Q1], v0, v1, F[_MAXSPEED], F[_MAXSPIN])
        status |= bits << (8 * c)
    status |= _part_speeds(buf, I, F)
    if mode != REPEL and step % (I[_INTERVAL] * I[_SUBSTEPS]) == 0:
        status |= _slow_checks(buf, cf, ci, ncon, I, F, S, mode, step)
    return status

