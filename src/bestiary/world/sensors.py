"""The simulation loop: sensors (paper §5.1), brains, motors and guards around MuJoCo's step.

Sensor layout per part (genome.model): joint angles 0..2 (radians, MuJoCo's hinge qpos: 0 in
the developed pose; missing DOFs and the root read 0), contacts 3..8 for faces
+x,-x,+y,-y,+z,-z (+1 touching, -1 not), 9..11 unit direction to the cube centre in the part's
frame (zeros when the task has no cube: `Ticker(cube_body=-1)`), 12..14 unit direction to the
opponent's centre of mass in the part's frame (zeros when there is no opponent, in `solo`).

Contacts: every contact of a part counts (ground, cube, opponent, its own parts, and the
collision proxy against its parent or child). The face is the one whose outward normal is
closest to the contact normal expressed in the part's frame (MuJoCo's contact normal points
from geom1 to geom2: it is the outward normal of geom1's surface and minus geom2's). The
normal, not the contact point, keeps thin plates right: the corners of a plate's big face
lie on its edges too.

Mirrored parts (PartInstance.mirrored) sense a mirrored world: their photosensor y component
is negated and their +y/-y contact faces swapped. A mirrored part's frame is the mirror image
of its original's composed with a flip of local y (develop.body), so a mirrored limb reads
exactly what its original reads in the mirror-image situation.

One physics step is: mj_step1 (kinematics and collisions of the current state), the momentum
projection, guards, sensors, each brain's step (two substeps), effectors -> data.ctrl (MuJoCo
clamps them to [-1, 1], so the torque never exceeds the motor's strength), mj_step2 (forces,
constraint solver, integration), then the step's external impulses and the work of its honest
forces are booked. Apart from the projection, mj_step1 and mj_step2 are exactly mj_step; the split
lets the brain sense the current state and act on it within the same step.

Momentum (issue 7; benchmarks/PHYSICS.md). MuJoCo's semi-implicit Euler step conserves M(q) v
only at the old configuration, so strong motors reversing make a free creature drift, by up to
metres per second: internal forces would move its centre of mass. Each creature therefore keeps a
reference linear momentum, angular momentum about its centre of mass, and centre-of-mass
position. After every step the reference gains the external impulse (`_external`: on the root's
free joint the generalized forces of internal pairs cancel, so those rows are the external force
and torque), and at the next mj_step1 the root's velocity, then its position, are corrected onto
the reference (`_conserve`). The step's kinematics stay those computed before the correction
(a shift well under a millimetre). `Ticker(conserve_momentum=False)` turns it off, for audits.

Speed (the headline figure of benchmarks/contest.py): the whole loop runs compiled. numba
calls MuJoCo's C functions mj_step1/mj_step2 directly (through ctypes, from the library the
Python bindings loaded), reads mjData through one flat float64 view of its buffer, the
contacts through a view of its arena (where MuJoCo always keeps them: d->contact = d->arena),
and ncon and the warning counters through views of the mjData struct, located from the
bindings' own arrays and verified by test writes. The brains step inside the loop through
bestiary.brain's compiled kernel. Python runs only between phases and, when a caller watches
or records, between frames.

Guards (world.guards) run in the same loop: every step the motion bits and MuJoCo's warning
counters, every `GuardConfig.interval` steps energies, stillness and rest.
"""

from __future__ import annotations

import ctypes
import glob
import hashlib
import inspect
import os
from collections.abc import Sequence

import mujoco
import numba
import numpy as np

from bestiary import brain as _brain_module
from bestiary.brain import Brain
from bestiary.brain import step_kernel as _brain_step  # the brain's compiled kernel
from bestiary.genome import model as _model
from bestiary.world import guards
from bestiary.world.build import CreatureIndex
from bestiary.world.guards import GuardConfig

# Modes of a phase
REPEL = 0  # passive, motion guards only (viability: parts pushing apart release energy)
PASSIVE = 1  # passive, plus the passive energy guard and rest detection (relaxation)
ACTIVE = 2  # sensors, brains and motors, plus the energy balance and stillness (contest)

# Constants of other modules, as literals: numba freezes globals into its cache, which is keyed
# on this file alone, so a changed value elsewhere must fail here at import, not run stale.
SENSORS_PER_PART, CONTACT_SENSOR_0, PHOTO_SENSOR_0 = 15, 3, 9
_NON_FINITE, _TOO_FAST, _TOO_SPINNING, _TOO_ENERGETIC, _ENERGY_LEAK, _PASSIVE_LEAK = 1, 2, 4, 8, 16, 32
assert (SENSORS_PER_PART, CONTACT_SENSOR_0, PHOTO_SENSOR_0) == (
    _model.SENSORS_PER_PART, _model.CONTACT_SENSOR_0, _model.PHOTO_SENSOR_0)
assert (_NON_FINITE, _TOO_FAST, _TOO_SPINNING, _TOO_ENERGETIC, _ENERGY_LEAK, _PASSIVE_LEAK) == (
    guards.NON_FINITE, guards.TOO_FAST, guards.TOO_SPINNING, guards.TOO_ENERGETIC, guards.ENERGY_LEAK,
    guards.PASSIVE_LEAK)

# Flags of a result beyond the per-creature guard bits (creature c: bits 8c..8c+7)
REST = 1 << 16
STILL = 1 << 17
WARNED = 1 << 18  # MuJoCo raised a warning (see guards.warning_reason)
_GUARD_MASK = (1 << 16) - 1

# int table header: sizes, then offsets into mjData's buffer view, contact columns, and where
# each sub-table starts in the int table (_O_), float table (_F_) and state array (_S_)
(_NPARTS, _NCRE, _NBODY, _CUBE, _INTERVAL, _STILL_STEPS, _SETTLE,
 _B_QPOS, _B_QVEL, _B_XPOS, _B_XMAT, _B_SUBCOM, _B_QFRC, _B_CTRL, _B_XIPOS, _B_XIMAT, _B_CVEL,
 _B_QCON, _B_QAPP, _B_XFRC, _B_QPAS, _B_QDMP,
 _C_GEOM, _C_EXCLUDE, _C_FRAME,
 _O_PARTS, _O_GEOMPART, _O_CRE, _O_OWNER, _O_ROOTID,
 _F_BMASS, _F_BINERTIA, _F_HALF, _F_CMASS, _F_ARMATURE, _F_DAMPING, _F_REACH,
 _S_WORK, _S_MOTOR, _S_OWN0, _S_KIN, _S_POT, _S_QUIET, _S_ANCHOR, _S_TOUCH, _S_MOM, _S_LOW, _PROJECT,
 _IHEADER) = range(49)  # fmt: skip
# part table columns
_P_BODY, _P_CRE, _P_ROW, _P_MIRROR, _P_Q, _PCOLS = 0, 1, 2, 3, 4, 7
# creature table columns
_K_Q0, _K_Q1, _K_V0, _K_V1, _K_A0, _K_A1, _K_OPP, _K_SENS, _K_EFF, _K_ROOT, _KCOLS = range(11)
# float table header
(_DT, _MAXSPEED, _MAXSPIN, _MAXKIN, _PASSIVE, _BALANCE, _FRACTION, _STILL, _REST, _GRAVITY,
 _GRAVITY_NOW, _FHEADER) = range(12)  # fmt: skip
# state header
_ANCHOR_STEP, _PEAK, _SHEADER = 0, 1, 2

_BUFFER_FIELDS = ("qpos", "qvel", "xpos", "xmat", "subtree_com", "qfrc_actuator", "ctrl", "xipos",
                  "ximat", "cvel", "qfrc_constraint", "qfrc_applied", "xfrc_applied", "qfrc_passive", "qfrc_damper")  # fmt: skip
# ---------------------------------------------------------------------------------------------
# compiled pieces; `buf` is the flat view of mjData's buffer, I/F/S the tables of `Ticker`


@numba.njit(cache=True, nogil=True, inline="always")
def _motion_status(buf, q0, q1, v0, v1, max_speed, max_spin):
    """Guard bits of one creature: its qpos buf[q0:q1] and qvel buf[v0:v1], free joint first."""
    for i in range(q0, q1):
        if not np.isfinite(buf[i]):
            return _NON_FINITE
    for i in range(v0, v1):
        if not np.isfinite(buf[i]):
            return _NON_FINITE
    status = 0
    speed2 = buf[v0] * buf[v0] + buf[v0 + 1] * buf[v0 + 1] + buf[v0 + 2] * buf[v0 + 2]
    if speed2 > max_speed * max_speed:
        status |= _TOO_FAST
    for i in range(v0 + 3, v1):
        if abs(buf[i]) > max_spin:
            status |= _TOO_SPINNING
            break
    return status


@numba.njit(cache=True, nogil=True, inline="always")
def _velocity_at(buf, v, rx, ry, rz):
    """World velocity of the point at (rx, ry, rz) from its tree's centre of mass, moving with
    the body whose cvel (angular, then linear velocity at that centre) is buf[v:v+6]."""
    wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
    return buf[v + 3] + wy * rz - wz * ry, buf[v + 4] + wz * rx - wx * rz, buf[v + 5] + wx * ry - wy * rx


@numba.njit(cache=True, nogil=True, inline="always")
def _body_energy(buf, v, x, r, c, mass, inertia, i0):
    """(kinetic, height * mass) of one body from mjData arrays in the flat view `buf`.

    v: offset of its cvel (angular, then linear velocity at the tree's centre of mass c);
    x: its centre of mass (xipos); r: its inertia frame (ximat, row-major); inertia[i0:i0+3]:
    its principal moments.
    """
    wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
    dx, dy, dz = buf[x] - buf[c], buf[x + 1] - buf[c + 1], buf[x + 2] - buf[c + 2]
    vx, vy, vz = _velocity_at(buf, v, dx, dy, dz)
    # angular velocity in the inertia frame: R^T w
    lx = buf[r] * wx + buf[r + 3] * wy + buf[r + 6] * wz
    ly = buf[r + 1] * wx + buf[r + 4] * wy + buf[r + 7] * wz
    lz = buf[r + 2] * wx + buf[r + 5] * wy + buf[r + 8] * wz
    kinetic = 0.5 * mass * (vx * vx + vy * vy + vz * vz) + 0.5 * (
        inertia[i0] * lx * lx + inertia[i0 + 1] * ly * ly + inertia[i0 + 2] * lz * lz
    )
    return kinetic, mass * buf[x + 2]



@numba.njit(cache=True, nogil=True, inline="always")
def _face(buf, r, nx, ny, nz, mirrored):
    """Index (FACES order) of the face whose outward normal is nearest world (nx, ny, nz);
    buf[r:r+9] is the part's rotation (row-major, part frame -> world)."""
    lx = buf[r] * nx + buf[r + 3] * ny + buf[r + 6] * nz
    ly = buf[r + 1] * nx + buf[r + 4] * ny + buf[r + 7] * nz
    lz = buf[r + 2] * nx + buf[r + 5] * ny + buf[r + 8] * nz
    ax, ay, az = abs(lx), abs(ly), abs(lz)
    if ax >= ay and ax >= az:
        return 0 if lx >= 0.0 else 1
    if ay >= az:
        if mirrored:
            return 3 if ly >= 0.0 else 2
        return 2 if ly >= 0.0 else 3
    return 4 if lz >= 0.0 else 5


@numba.njit(cache=True, nogil=True, inline="always")
def _direction(f, at, buf, r, vx, vy, vz, mirrored):
    """Write world vector (vx, vy, vz) as a unit vector in the part's frame into f[at:at+3]
    (mirrored parts: y negated)."""
    lx = buf[r] * vx + buf[r + 3] * vy + buf[r + 6] * vz
    ly = buf[r + 1] * vx + buf[r + 4] * vy + buf[r + 7] * vz
    lz = buf[r + 2] * vx + buf[r + 5] * vy + buf[r + 8] * vz
    norm = np.sqrt(lx * lx + ly * ly + lz * lz)
    if norm > 1e-12:
        lx, ly, lz = lx / norm, ly / norm, lz / norm
    else:
        lx, ly, lz = 0.0, 0.0, 0.0
    f[at] = lx
    f[at + 1] = -ly if mirrored else ly
    f[at + 2] = lz


@numba.njit(cache=True, nogil=True)
def _sense(buf, cf, ci, ncon, I, S, fa, fb):
    """Write every part's 15 sensors into its brain's float buffer."""
    n_parts = I[_NPARTS]
    xpos, xmat, qpos, subcom = I[_B_XPOS], I[_B_XMAT], I[_B_QPOS], I[_B_SUBCOM]
    parts, geom_part, cre, cube = I[_O_PARTS], I[_O_GEOMPART], I[_O_CRE], I[_CUBE]
    touch = I[_S_TOUCH]
    for k in range(6 * n_parts):
        S[touch + k] = -1.0
    g_col, x_col, f_col = I[_C_GEOM], I[_C_EXCLUDE], I[_C_FRAME]
    for i in range(ncon):
        if ci[i, x_col] != 0:  # a contact MuJoCo does not turn into forces
            continue
        nx, ny, nz = cf[i, f_col], cf[i, f_col + 1], cf[i, f_col + 2]
        for side in range(2):
            g = ci[i, g_col + side]
            if g < 0:
                continue
            p = I[geom_part + g]
            if p < 0:
                continue
            row = parts + _PCOLS * p
            sign = 1.0 if side == 0 else -1.0
            r = xmat + 9 * I[row + _P_BODY]
            face = _face(buf, r, sign * nx, sign * ny, sign * nz, I[row + _P_MIRROR] != 0)
            S[touch + 6 * p + face] = 1.0
    for p in range(n_parts):
        row = parts + _PCOLS * p
        c = I[row + _P_CRE]
        f = fa if c == 0 else fb
        crow = cre + _KCOLS * c
        at = I[crow + _K_SENS] + SENSORS_PER_PART * I[row + _P_ROW]
        b = I[row + _P_BODY]
        mirrored = I[row + _P_MIRROR] != 0
        for k in range(3):
            q = I[row + _P_Q + k]
            f[at + k] = buf[qpos + q] if q >= 0 else 0.0
        for k in range(6):
            f[at + CONTACT_SENSOR_0 + k] = S[touch + 6 * p + k]
        x = xpos + 3 * b
        r = xmat + 9 * b
        if cube >= 0:
            t = xpos + 3 * cube
            _direction(f, at + PHOTO_SENSOR_0, buf, r, buf[t] - buf[x], buf[t + 1] - buf[x + 1],
                       buf[t + 2] - buf[x + 2], mirrored)  # fmt: skip
        else:  # no first target (a task without the cube)
            for k in range(3):
                f[at + PHOTO_SENSOR_0 + k] = 0.0
        o = I[crow + _K_OPP]
        if o >= 0:
            t = subcom + 3 * o
            _direction(f, at + PHOTO_SENSOR_0 + 3, buf, r, buf[t] - buf[x], buf[t + 1] - buf[x + 1],
                       buf[t + 2] - buf[x + 2], mirrored)  # fmt: skip
        else:
            for k in range(3):
                f[at + PHOTO_SENSOR_0 + 3 + k] = 0.0


@numba.njit(cache=True, nogil=True)
def _energy(buf, I, F, S):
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


@numba.njit(cache=True, nogil=True)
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


@numba.njit(cache=True, nogil=True)
def _slow_checks(buf, I, F, S, mode, step):
    """Energy guards, rest and stillness; returns guard bits and flags."""
    status = 0
    n_cre = I[_NCRE]
    kin, pot, own0, work, motor, cmass = I[_S_KIN], I[_S_POT], I[_S_OWN0], I[_S_WORK], I[_S_MOTOR], I[_F_CMASS]
    low = I[_S_LOW]
    _energy(buf, I, F, S)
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
            status |= _TOO_ENERGETIC << (8 * c)
    if mode == PASSIVE:
        resting = True
        for c in range(n_cre):
            if S[kin + c] + S[pot + c] - S[own0 + c] > F[_PASSIVE] * F[cmass + c]:
                status |= _PASSIVE_LEAK << (8 * c)
            S[quiet + c] = S[quiet + c] + 1.0 if S[kin + c] < F[_REST] * F[cmass + c] else 0.0
            resting = resting and S[quiet + c] >= I[_SETTLE]
        if resting:
            status |= REST
        return status
    for c in range(n_cre):
        # the energy balance: what the creature gained beyond the work of the honest forces
        # acting on it (motors, damping, contacts, limits: `_work`), per kg of its own mass
        surplus = (S[kin + c] + S[pot + c] - S[own0 + c] - S[work + c]) / F[cmass + c]
        # measured from its lowest value so far: the integrator's own dissipation (the balance
        # only ever drifts down on its own) must not hide a later gain
        S[low + c] = min(S[low + c], surplus)
        rise = surplus - S[low + c]
        S[_PEAK] = max(S[_PEAK], rise)
        if rise > F[_BALANCE] + F[_FRACTION] * abs(S[motor + c]) / F[cmass + c]:
            status |= _ENERGY_LEAK << (8 * c)
    if _displacement(buf, I, F, S, False) > F[_STILL]:
        _displacement(buf, I, F, S, True)
        S[_ANCHOR_STEP] = step
    elif step - S[_ANCHOR_STEP] >= I[_STILL_STEPS]:
        status |= STILL
    return status


@numba.njit(cache=True, nogil=True, inline="always")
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
        vx, vy, vz = _velocity_at(buf, v, rx, ry, rz)
        if np.sqrt(vx * vx + vy * vy + vz * vz) + np.sqrt(wx * wx + wy * wy + wz * wz) * F[reach + p] > limit:
            status |= _TOO_FAST << (8 * I[row + _P_CRE])
    return status


@numba.njit(cache=True, nogil=True)
def _check(buf, I, F, S, mode, step):
    """Guards on the current state (after mj_step1); guard bits and flags."""
    status = 0
    cre, qpos, qvel = I[_O_CRE], I[_B_QPOS], I[_B_QVEL]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        v0, v1 = qvel + I[row + _K_V0], qvel + I[row + _K_V1]
        bits = _motion_status(buf, qpos + I[row + _K_Q0], qpos + I[row + _K_Q1], v0, v1, F[_MAXSPEED], F[_MAXSPIN])
        status |= bits << (8 * c)
    status |= _part_speeds(buf, I, F)
    if mode != REPEL and step % I[_INTERVAL] == 0:
        status |= _slow_checks(buf, I, F, S, mode, step)
    return status


@numba.njit(cache=True, nogil=True)
def _work(buf, I, F, S):
    """After mj_step2: the work of every honest force over the step just taken, each force
    times the velocity it produced (the energy balance's budget, module docstring of guards).

    Per creature: motors, passive forces, joint damping as the implicit integrator applies it
    (-b v at the new velocity) and constraints (contacts, joint limits). Applied forces (qfrc_applied, xfrc_applied) are not
    honest sources and are left out: an energy leak through them is what the guard finds."""
    cre, qvel, act, qpas, qdmp, qcon = I[_O_CRE], I[_B_QVEL], I[_B_QFRC], I[_B_QPAS], I[_B_QDMP], I[_B_QCON]
    work, motor, damping, dt = I[_S_WORK], I[_S_MOTOR], I[_F_DAMPING], F[_DT]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        v0, v1 = I[row + _K_V0], I[row + _K_V1]
        total, motors = 0.0, 0.0
        for i in range(v0, v1):
            v = buf[qvel + i]
            m = buf[act + i] * v
            motors += m
            total += m + (buf[qpas + i] - buf[qdmp + i] + buf[qcon + i]) * v - F[damping + i] * v * v
        S[work + c] += total * dt
        S[motor + c] += motors * dt


@numba.njit(cache=True, nogil=True)
def _momenta(buf, I, F, c, out):
    """Creature c's linear momentum (kg m/s), angular momentum about its centre of mass
    (kg m^2/s) and inertia tensor about it (row-major) into out[0:3], out[3:6], out[6:15];
    from the current kinematics and velocities (after mj_step1)."""
    cvel, xipos, ximat, subcom = I[_B_CVEL], I[_B_XIPOS], I[_B_XIMAT], I[_B_SUBCOM]
    owner, bmass, binertia = I[_O_OWNER], I[_F_BMASS], I[_F_BINERTIA]
    root = I[I[_O_CRE] + _KCOLS * c + _K_ROOT]
    cx = subcom + 3 * root
    for i in range(15):
        out[i] = 0.0
    for b in range(1, I[_NBODY]):
        if I[owner + b] != c:
            continue
        v, x, r, m = cvel + 6 * b, xipos + 3 * b, ximat + 9 * b, F[bmass + b]
        wx, wy, wz = buf[v], buf[v + 1], buf[v + 2]
        rx, ry, rz = buf[x] - buf[cx], buf[x + 1] - buf[cx + 1], buf[x + 2] - buf[cx + 2]
        # cvel's linear part is the velocity of the point at the tree's centre of mass
        vx, vy, vz = _velocity_at(buf, v, rx, ry, rz)
        out[0] += m * vx
        out[1] += m * vy
        out[2] += m * vz
        # world inertia R diag(I) R^T, its product with w, and the parallel-axis term
        i0 = binertia + 3 * b
        for a in range(3):
            for e in range(3):
                t = (buf[r + 3 * a] * F[i0] * buf[r + 3 * e] + buf[r + 3 * a + 1] * F[i0 + 1] * buf[r + 3 * e + 1]
                     + buf[r + 3 * a + 2] * F[i0 + 2] * buf[r + 3 * e + 2])  # fmt: skip
                out[6 + 3 * a + e] += t
        out[3] += m * (ry * vz - rz * vy)
        out[4] += m * (rz * vx - rx * vz)
        out[5] += m * (rx * vy - ry * vx)
        r2 = rx * rx + ry * ry + rz * rz
        out[6] += m * (r2 - rx * rx)
        out[7] -= m * rx * ry
        out[8] -= m * rx * rz
        out[9] -= m * ry * rx
        out[10] += m * (r2 - ry * ry)
        out[11] -= m * ry * rz
        out[12] -= m * rz * rx
        out[13] -= m * rz * ry
        out[14] += m * (r2 - rz * rz)
        # spin part: (R diag(I) R^T) w, accumulated separately from the tensor above
        for a in range(3):
            out[3 + a] += ((buf[r + 3 * a] * F[i0] * (buf[r] * wx + buf[r + 3] * wy + buf[r + 6] * wz))
                           + (buf[r + 3 * a + 1] * F[i0 + 1] * (buf[r + 1] * wx + buf[r + 4] * wy + buf[r + 7] * wz))
                           + (buf[r + 3 * a + 2] * F[i0 + 2] * (buf[r + 2] * wx + buf[r + 5] * wy + buf[r + 8] * wz)))  # fmt: skip


@numba.njit(cache=True, nogil=True)
def _conserve(buf, I, F, S, step, tmp):
    """Momentum projection, after mj_step1: internal forces cannot move a centre of mass.

    At step 0 each creature's momenta become the reference. Later the reference has grown by
    the external impulses of every step (`_external`), and the root's velocity is corrected so
    that the creature's angular momentum about its centre of mass, then its linear momentum,
    equal the reference exactly: the first-order integrator's momentum error is removed at
    every step (module docstring)."""
    cre, qpos, qvel, xpos, xmat, subcom = I[_O_CRE], I[_B_QPOS], I[_B_QVEL], I[_B_XPOS], I[_B_XMAT], I[_B_SUBCOM]
    if I[_PROJECT] == 0:
        return
    mom = I[_S_MOM]
    for c in range(I[_NCRE]):
        _momenta(buf, I, F, c, tmp)
        ref = mom + 9 * c
        if step == 0:
            for i in range(6):
                S[ref + i] = tmp[i]
            cx = subcom + 3 * I[cre + _KCOLS * c + _K_ROOT]
            for i in range(3):
                S[ref + 6 + i] = buf[cx + i]
            continue
        row = cre + _KCOLS * c
        root, v0 = I[row + _K_ROOT], qvel + I[row + _K_V0]
        mass = F[I[_F_CMASS] + c]
        # angular: solve Ic dw = Lref - L (Cramer's rule on the symmetric 3x3 tensor)
        a, b_, c_, d, e, f = tmp[6], tmp[7], tmp[8], tmp[10], tmp[11], tmp[14]
        det = a * (d * f - e * e) - b_ * (b_ * f - e * c_) + c_ * (b_ * e - d * c_)
        lx, ly, lz = S[ref + 3] - tmp[3], S[ref + 4] - tmp[4], S[ref + 5] - tmp[5]
        wx = wy = wz = 0.0
        if det > 1e-300:
            wx = (lx * (d * f - e * e) - b_ * (ly * f - e * lz) + c_ * (ly * e - d * lz)) / det
            wy = (a * (ly * f - e * lz) - lx * (b_ * f - e * c_) + c_ * (b_ * lz - ly * c_)) / det
            wz = (a * (d * lz - ly * e) - b_ * (b_ * lz - ly * c_) + lx * (b_ * e - d * c_)) / det
        r = xmat + 9 * root
        # the free joint's angular velocity is in the root's frame: add R^T dw
        buf[v0 + 3] += buf[r] * wx + buf[r + 3] * wy + buf[r + 6] * wz
        buf[v0 + 4] += buf[r + 1] * wx + buf[r + 4] * wy + buf[r + 7] * wz
        buf[v0 + 5] += buf[r + 2] * wx + buf[r + 5] * wy + buf[r + 8] * wz
        # that turned the whole creature about its root's origin, moving its centre of mass
        x, cx = xpos + 3 * root, subcom + 3 * root
        dx, dy, dz = buf[cx] - buf[x], buf[cx + 1] - buf[x + 1], buf[cx + 2] - buf[x + 2]
        px = tmp[0] + mass * (wy * dz - wz * dy)
        py = tmp[1] + mass * (wz * dx - wx * dz)
        pz = tmp[2] + mass * (wx * dy - wy * dx)
        ux, uy, uz = (S[ref] - px) / mass, (S[ref + 1] - py) / mass, (S[ref + 2] - pz) / mass
        buf[v0] += ux
        buf[v0 + 1] += uy
        buf[v0 + 2] += uz
        # position: the centre of mass moves by the corrected velocity (semi-implicit Euler, as
        # MuJoCo moves a free body); the integrator's position update of the joints moved it
        # otherwise (a second-order error that does not average out), so the whole creature is
        # shifted onto the reference (this step's kinematics stay those before the shift)
        q0, dt = qpos + I[row + _K_Q0], F[_DT]
        for i in range(3):
            S[ref + 6 + i] += dt * S[ref + i] / mass
            buf[q0 + i] += S[ref + 6 + i] - buf[cx + i]


@numba.njit(cache=True, nogil=True)
def _external(buf, I, F, S):
    """After mj_step2: add the step's external impulses to each creature's momentum reference.

    On the root's free joint the generalized forces of internal pairs (own contacts, joint
    limits, motors, damping) cancel, so its rows of qfrc_constraint + qfrc_applied +
    qfrc_passive are the external force (world frame) and torque about the root's origin (root
    frame); xfrc_applied (at each body's centre of mass) and gravity are added."""
    cre, xpos, xmat, subcom, xipos = I[_O_CRE], I[_B_XPOS], I[_B_XMAT], I[_B_SUBCOM], I[_B_XIPOS]
    qcon, qapp, qpas, xfrc, owner = I[_B_QCON], I[_B_QAPP], I[_B_QPAS], I[_B_XFRC], I[_O_OWNER]
    mom, dt, g = I[_S_MOM], F[_DT], F[_GRAVITY_NOW]
    for c in range(I[_NCRE]):
        row = cre + _KCOLS * c
        root, v0 = I[row + _K_ROOT], I[row + _K_V0]
        x, r, cx = xpos + 3 * root, xmat + 9 * root, subcom + 3 * root
        a, p_, q_ = qcon + v0, qapp + v0, qpas + v0
        fx, fy, fz = buf[a] + buf[p_] + buf[q_], buf[a + 1] + buf[p_ + 1] + buf[q_ + 1], buf[a + 2] + buf[p_ + 2] + buf[q_ + 2]
        mx, my, mz = buf[a + 3] + buf[p_ + 3] + buf[q_ + 3], buf[a + 4] + buf[p_ + 4] + buf[q_ + 4], buf[a + 5] + buf[p_ + 5] + buf[q_ + 5]
        # torque about the root's origin in world frame
        tx = buf[r] * mx + buf[r + 1] * my + buf[r + 2] * mz
        ty = buf[r + 3] * mx + buf[r + 4] * my + buf[r + 5] * mz
        tz = buf[r + 6] * mx + buf[r + 7] * my + buf[r + 8] * mz
        for b in range(1, I[_NBODY]):
            if I[owner + b] != c:
                continue
            q = xfrc + 6 * b
            bx, by, bz = buf[q], buf[q + 1], buf[q + 2]
            if bx == 0.0 and by == 0.0 and bz == 0.0 and buf[q + 3] == 0.0 and buf[q + 4] == 0.0 and buf[q + 5] == 0.0:
                continue
            p = xipos + 3 * b
            rx, ry, rz = buf[p] - buf[x], buf[p + 1] - buf[x + 1], buf[p + 2] - buf[x + 2]
            fx += bx
            fy += by
            fz += bz
            tx += buf[q + 3] + ry * bz - rz * by
            ty += buf[q + 4] + rz * bx - rx * bz
            tz += buf[q + 5] + rx * by - ry * bx
        # about the centre of mass: tau_c = tau_root - (c - root) x F (gravity has no moment there)
        dx, dy, dz = buf[cx] - buf[x], buf[cx + 1] - buf[x + 1], buf[cx + 2] - buf[x + 2]
        tx -= dy * fz - dz * fy
        ty -= dz * fx - dx * fz
        tz -= dx * fy - dy * fx
        ref = mom + 9 * c
        mass = F[I[_F_CMASS] + c]
        S[ref] += dt * fx
        S[ref + 1] += dt * fy
        S[ref + 2] += dt * (fz - mass * g)
        S[ref + 3] += dt * tx
        S[ref + 4] += dt * ty
        S[ref + 5] += dt * tz


@numba.njit(cache=True, nogil=True, inline="always")
def _warned(warn):
    for k in range(1, warn.shape[0], 2):  # (lastinfo, number) pairs
        if warn[k] != 0:
            return True
    return False


def _make_advance(tag: str):
    """The compiled loop. It calls bestiary.brain's kernel, whose code numba's cache stores
    inside this function's, keyed on this file only; so `tag`, a hash of brain.py's source, is
    a closure variable, which numba's cache key does include: the cache is rebuilt whenever
    the brain changes."""

    @numba.njit(cache=True)
    def advance(step1, step2, model, data, ncon, warn, buf, cf, ci, I, F, S, tmp, fa, ia, fb, ib,
                mode, step0, n, stop, final):  # fmt: skip
        assert len(tag) > 0
        halt = _GUARD_MASK | stop
        dt = F[_DT]
        cre, ctrl = I[_O_CRE], I[_B_CTRL]
        for k in range(n):
            step1(model, data)
            if _warned(warn):
                return WARNED, k
            _conserve(buf, I, F, S, step0 + k, tmp)
            status = _check(buf, I, F, S, mode, step0 + k)
            if status & halt:
                return status, k
            if mode == ACTIVE:
                _sense(buf, cf, ci, ncon[0], I, S, fa, fb)
                for c in range(I[_NCRE]):
                    f, ints = (fa, ia) if c == 0 else (fb, ib)
                    _brain_step(f, ints, dt)
                    row = cre + _KCOLS * c
                    a0, eff = I[row + _K_A0], I[row + _K_EFF]
                    for j in range(I[row + _K_A1] - a0):
                        buf[ctrl + a0 + j] = f[eff + j]
            step2(model, data)
            if _warned(warn):
                return WARNED, k + 1
            _external(buf, I, F, S)
            if mode == ACTIVE:
                _work(buf, I, F, S)
        if final:
            step1(model, data)  # the final state's kinematics, for its guards
            if _warned(warn):
                return WARNED, n
            _conserve(buf, I, F, S, step0 + n, tmp)
            return _check(buf, I, F, S, mode, step0 + n), n
        return 0, n

    return advance


def _source_tag() -> str:
    return hashlib.sha256(inspect.getsource(_brain_module).encode()).hexdigest()


_advance = _make_advance(_source_tag())


def _load_steps():
    """ctypes handles of mj_step1 and mj_step2 from the MuJoCo library the bindings use, or None."""
    folder = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(folder, pattern))):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            steps = []
            for name in ("mj_step1", "mj_step2"):
                fn = getattr(lib, name)
                fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
                fn.restype = None
                steps.append(fn)
            return tuple(steps)
    return None


_STEPS = _load_steps()


def _quiet_mujoco() -> None:
    """Route MuJoCo's warning printer (stdout and MUJOCO_LOG.TXT in the working directory) to
    nowhere, unless the user installed one: warnings are read from mjData's counters and
    become disqualification reasons."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_ignore)


def _ignore(message: str) -> None:
    return None


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


def _flat_view(address: int, nbytes: int, dtype: type) -> np.ndarray:
    raw = (ctypes.c_char * nbytes).from_address(address)
    return np.frombuffer(raw, dtype=dtype)


def buffer_view(data: mujoco.MjData, names: Sequence[str]) -> tuple[np.ndarray, dict[str, int]]:
    """One float64 array over mjData's buffer spanning `names`, and each array's offset in it.

    mjData keeps all its fixed-size arrays in one allocation for its lifetime; keep `data`
    alive as long as the view.
    """
    arrays = {n: getattr(data, n) for n in names}
    base = min(_address(a) for a in arrays.values())
    end = max(_address(a) + a.nbytes for a in arrays.values())
    view = _flat_view(base, end - base, np.float64)
    offsets = {}
    for n, a in arrays.items():
        delta = _address(a) - base
        if delta % 8 or a.dtype != np.float64:
            raise RuntimeError(f"mjData.{n} is not an aligned float64 array")
        offsets[n] = delta // 8
    return view, offsets


def contact_views(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """float64 and int32 views of mjData's contact array at full arena capacity.

    MuJoCo places the contacts at the start of the arena (d->contact = d->arena after every
    mj_clearEfc), so the address is fixed for the data's lifetime; only the first `data.ncon`
    rows are meaningful. Returns (floats (cap, stride/8), ints (cap, stride/4), columns).
    """
    restore = data.ncon == 0
    if restore:
        data.ncon = 1  # to see the arena's address through the bindings; nothing is read
    try:
        c = data.contact
        base = _address(c.dist)
        stride = c.dist.strides[0]
        columns = {
            "frame": (_address(c.frame) - base) // 8,
            "geom": (_address(c.geom) - base) // 4,
            "exclude": (_address(c.exclude) - base) // 4,
        }
    finally:
        if restore:
            data.ncon = 0
    capacity = max(1, data.narena // stride)
    raw_f = _flat_view(base, capacity * stride, np.float64).reshape(capacity, stride // 8)
    raw_i = _flat_view(base, capacity * stride, np.int32).reshape(capacity, stride // 4)
    return raw_f, raw_i, columns


def struct_views(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray] | None:
    """int32 views of mjData.ncon (1,) and of the warning counters ((lastinfo, number) pairs).

    mjData declares `int ncon` right after its timer statistics; the address is derived from
    the bindings' view of those and verified by writing through the bindings and reading
    back. None if the check fails.
    """
    warn = data.warning
    warn_view = _flat_view(_address(warn.lastinfo), 8 * len(warn.number), np.int32)
    timer = data.timer
    after_timer = _address(timer.duration) + timer.duration.strides[0] * len(timer.duration)
    ncon_view = _flat_view(after_timer, 4, np.int32)
    saved = data.ncon
    try:
        for probe in (123457, 7654321, saved):
            data.ncon = probe
            if int(ncon_view[0]) != probe:
                return None
    finally:
        data.ncon = saved
    probe_warn = warn_view.copy()
    if not np.array_equal(probe_warn[1::2], warn.number) or not np.array_equal(probe_warn[0::2], warn.lastinfo):
        return None
    return ncon_view, warn_view


def _brain_arrays(brain: Brain | None) -> tuple[np.ndarray, np.ndarray, int, int]:
    """(floats, ints, sensor offset, effector offset) of a brain's packed buffers.

    The loop steps the brain with bestiary.brain.step_kernel(floats, ints, dt), exactly what
    Brain.step does, and addresses its sensors and effectors inside the float buffer (they
    are views into it). None (the empty second slot of a solo) gets a dummy.
    """
    if brain is None:
        return np.zeros(1), np.zeros(3, dtype=np.int64), 0, 0
    f, ints = brain.floats, brain.ints
    for name, view in (("sensors", brain.sensors), ("effectors", brain.effectors)):
        if view.size and not np.shares_memory(f, view):
            raise RuntimeError(f"Brain.{name} must be a view into the brain's float buffer")
    sensors = (_address(brain.sensors) - _address(f)) // 8 if brain.sensors.size else 0
    effectors = (_address(brain.effectors) - _address(f)) // 8 if brain.effectors.size else 0
    return f, ints, sensors, effectors


class Ticker:
    """The simulation loop for the creatures (and cube) of one model.

    `start()` begins a phase (zero motor work, energies, anchors); `advance(mode, step0, n)`
    runs physics steps step0 .. step0+n-1 of the phase (module docstring) and returns
    (result, steps taken): the guard bits of each creature (`bits(result, c)`) and the REST,
    STILL and WARNED flags; it stops at the first guard bit or `stop` flag, before the step
    in which it was found. `final=True` then checks the final state too. `brains[c]` is
    creature c's brain; it is stepped only in ACTIVE mode.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        creatures: Sequence[CreatureIndex],
        brains: Sequence[Brain],
        cube_body: int,
        guard: GuardConfig,
        still_distance: float = 0.01,
        still_seconds: float = 1.0,
        relax_rest: float = 1e-3,
        relax_settle: float = 0.2,
        conserve_momentum: bool = True,
    ) -> None:
        if not 1 <= len(creatures) <= 2 or len(brains) != len(creatures):
            raise ValueError("creatures: one or two, with one brain each")
        for k, b_ in enumerate(brains):
            if b_ is None:
                raise ValueError(f"brains[{k}]: None; every creature needs a brain")
        _quiet_mujoco()
        self.model, self.data = model, data
        self.creatures = tuple(creatures)
        self.buf, offsets = buffer_view(data, _BUFFER_FIELDS)
        self.cf, self.ci, columns = contact_views(data)
        if _STEPS is None:
            raise RuntimeError(f"cannot load MuJoCo's library from {os.path.dirname(mujoco.__file__)}")
        self._struct = struct_views(data)
        if self._struct is None:
            raise RuntimeError(f"mujoco {mujoco.__version__}: cannot locate mjData.ncon; the struct layout changed")
        dt = float(model.opt.timestep)
        n_cre = len(creatures)
        n_parts = sum(c.n_parts for c in creatures)

        arrays = [_brain_arrays(b) for b in brains] + [_brain_arrays(None)] * (2 - n_cre)
        (self.fa, self.ia, _, _), (self.fb, self.ib, _, _) = arrays[0], arrays[1]

        parts, table = [], []
        owner = np.full(model.nbody, -1, dtype=np.int64)
        geom_part = np.full(model.ngeom, -1, dtype=np.int64)
        for k, c in enumerate(creatures):
            b_ = brains[k]
            n_act = c.actuators.stop - c.actuators.start
            if b_.sensors.shape != (c.n_parts, SENSORS_PER_PART):
                raise ValueError(f"brains[{k}].sensors: shape {b_.sensors.shape} does not fit {c.n_parts} parts")
            if b_.effectors.shape != (n_act,):
                raise ValueError(f"brains[{k}].effectors: shape {b_.effectors.shape} does not fit {n_act} motors")
            _, _, sens0, eff0 = arrays[k]
            other = creatures[1 - k].root if n_cre == 2 else -1
            table.append([c.qpos.start, c.qpos.stop, c.dofs.start, c.dofs.stop, c.actuators.start,
                          c.actuators.stop, other, sens0, eff0, c.root])  # fmt: skip
            first = len(parts)
            for i in range(c.n_parts):
                b = int(c.bodies[i])
                parts.append([b, k, i, int(c.mirrored[i]), *c.angle_qpos[i]])
                owner[b] = k
                # every geom of a part's body (its box and any proxy) senses for that part
                geom_part[model.body_geomadr[b] : model.body_geomadr[b] + model.body_geomnum[b]] = first + i

        sections_i = [np.array(parts, np.int64).ravel(), geom_part, np.array(table, np.int64).ravel(),
                      owner, model.body_rootid.astype(np.int64)]  # fmt: skip
        header = np.zeros(_IHEADER, np.int64)
        header[_NPARTS], header[_NCRE], header[_NBODY] = n_parts, n_cre, model.nbody
        header[_CUBE] = max(int(cube_body), -1)  # -1: no first photosensor target, it reads zeros
        header[_INTERVAL] = guard.interval
        header[_PROJECT] = int(conserve_momentum)
        header[_STILL_STEPS] = round(still_seconds / dt)
        header[_SETTLE] = max(1, int(np.ceil(relax_settle / (guard.interval * dt))))
        for slot, name in zip(range(_B_QPOS, _B_QDMP + 1), _BUFFER_FIELDS):
            header[slot] = offsets[name]
        header[_C_GEOM], header[_C_EXCLUDE], header[_C_FRAME] = columns["geom"], columns["exclude"], columns["frame"]
        at = _IHEADER
        for slot, section in zip(range(_O_PARTS, _O_ROOTID + 1), sections_i):
            header[slot] = at
            at += len(section)

        half = np.concatenate([c.half_size.ravel() for c in creatures])
        sections_f = [model.body_mass.astype(float), model.body_inertia.astype(float).ravel(), half,
                      np.array([c.mass for c in creatures]), model.dof_armature.astype(float),
                      model.dof_damping.astype(float), np.linalg.norm(half.reshape(-1, 3), axis=1)]  # fmt: skip
        f_head = np.zeros(_FHEADER)
        f_head[_DT], f_head[_MAXSPEED], f_head[_MAXSPIN] = dt, guard.max_speed, guard.max_spin
        f_head[_MAXKIN], f_head[_PASSIVE] = guard.max_kinetic, guard.passive_tolerance
        f_head[_BALANCE], f_head[_FRACTION] = guard.balance_tolerance, guard.balance_fraction
        f_head[_STILL], f_head[_REST] = still_distance, relax_rest
        f_head[_GRAVITY] = f_head[_GRAVITY_NOW] = -float(model.opt.gravity[2])
        at_f = _FHEADER
        for slot, section in zip(range(_F_BMASS, _F_REACH + 1), sections_f):
            header[slot] = at_f
            at_f += len(section)

        sizes = [n_cre, n_cre, n_cre, n_cre, n_cre, n_cre, 24 * n_parts, 6 * n_parts, 9 * n_cre, n_cre]
        at_s = _SHEADER
        for slot, size in zip(range(_S_WORK, _S_LOW + 1), sizes):
            header[slot] = at_s
            at_s += size

        self.I = np.concatenate([header, *sections_i])
        self.F = np.concatenate([f_head, *sections_f])
        self.S = np.zeros(at_s)
        self._tmp = np.zeros(15)  # scratch of the momentum projection

    def start(self) -> None:
        """Begin a phase: zero the motor work, energies, anchors and momentum references (the
        next step is step 0); gravity as the model's flags have it now."""
        self.S[:] = 0.0
        m, I, F = self.model, self.I, self.F
        off = m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
        F[_GRAVITY_NOW] = 0.0 if off else F[_GRAVITY]
        # masses as the model has them now (a caller may have changed them since)
        n_cre = len(self.creatures)
        F[I[_F_BMASS] : I[_F_BMASS] + m.nbody] = m.body_mass
        F[I[_F_BINERTIA] : I[_F_BINERTIA] + 3 * m.nbody] = m.body_inertia.ravel()
        F[I[_F_CMASS] : I[_F_CMASS] + n_cre] = [m.body_subtreemass[c.root] for c in self.creatures]

    def balance_peak(self) -> float:
        """The largest rise of any creature's energy balance in the phase so far (energy gained
        beyond the work of the honest forces on it), J per kg of its own mass: how close the
        phase came to the guard."""
        return float(self.S[_PEAK])

    def advance(self, mode: int, step0: int, n: int, stop: int = 0, final: bool = False) -> tuple[int, int]:
        """Run up to n physics steps (class docstring); (result, steps taken)."""
        ncon, warn = self._struct
        result, done = _advance(_STEPS[0], _STEPS[1], self.model._address, self.data._address, ncon, warn,
                                self.buf, self.cf, self.ci, self.I, self.F, self.S, self._tmp, self.fa, self.ia,
                                self.fb, self.ib, mode, step0, n, stop, final)  # fmt: skip
        return int(result), int(done)

    def energies(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(world mechanical energy, kinetic per creature, potential per creature), J, from the
        current kinematics (call mj_forward first)."""
        total = _energy(self.buf, self.I, self.F, self.S)
        n = len(self.creatures)
        kin, pot = self.I[_S_KIN], self.I[_S_POT]
        return total, self.S[kin : kin + n].copy(), self.S[pot : pot + n].copy()

    @staticmethod
    def bits(result: int, creature: int) -> int:
        """The guard bits of one creature in a result."""
        return (result >> (8 * creature)) & 0xFF
