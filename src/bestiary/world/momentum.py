"""Momentum projection (issue 7; benchmarks/PHYSICS.md): internal forces never move a centre of mass.

MuJoCo's semi-implicit Euler step conserves M(q) v only at the old configuration, so strong
motors reversing make a free creature drift, by up to metres per second: internal forces would
move its centre of mass. Each creature therefore keeps a reference linear momentum, angular
momentum about its centre of mass, and centre-of-mass position. After every step the reference
gains the external impulse (`external`: on the root's free joint the generalized forces of
internal pairs cancel, so those rows are the external force and torque), and after the next
step's position stage the root's velocity, then its position, are corrected onto the reference
(`conserve`), before the velocity stage computes what depends on the velocities (the contact
solver's reference among them: world.loop._stages). The step's kinematics stay those computed
before the position's correction (a shift well under a millimetre). `Ticker(conserve_momentum=False)` turns it off, for audits. (world.drift does the
same for the integrator's energy error.)

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import numba

from bestiary.world.mjdata import point_velocity
from bestiary.world.tables import (
    _B_CVEL,
    _B_QAPP,
    _B_QCON,
    _B_QPAS,
    _B_QPOS,
    _B_QVEL,
    _B_SUBCOM,
    _B_XFRC,
    _B_XIMAT,
    _B_XIPOS,
    _B_XMAT,
    _B_XPOS,
    _DT,
    _F_BINERTIA,
    _F_BMASS,
    _F_CMASS,
    _GRAVITY_NOW,
    _K_Q0,
    _K_ROOT,
    _K_V0,
    _KCOLS,
    _NBODY,
    _NCRE,
    _O_CRE,
    _O_OWNER,
    _PROJECT,
    _S_MOM,
)  # fmt: skip


@numba.njit(nogil=True)
def momenta(buf, I, F, c, out):
    """Creature c's linear momentum (kg m/s), angular momentum about its centre of mass
    (kg m^2/s) and inertia tensor about it (row-major) into out[0:3], out[3:6], out[6:15];
    from the current kinematics and the bodies' velocities (cvel)."""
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
        vx, vy, vz = point_velocity(buf, v, rx, ry, rz)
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


@numba.njit(nogil=True, inline="always")
def solve3(a, b, c, d, e, f, det, x, y, z):
    """The solution w of the symmetric system [[a b c] [b d e] [c e f]] w = (x, y, z), det its
    determinant (Cramer's rule)."""
    wx = (x * (d * f - e * e) - b * (y * f - e * z) + c * (y * e - d * z)) / det
    wy = (a * (y * f - e * z) - x * (b * f - e * c) + c * (b * z - y * c)) / det
    wz = (a * (d * z - y * e) - b * (b * z - y * c) + x * (b * e - d * c)) / det
    return wx, wy, wz


@numba.njit(nogil=True)
def conserve(buf, I, F, S, step, tmp):
    """Momentum projection, after the position stage: internal forces cannot move a centre of mass.

    At step 0 each creature's momenta become the reference. Later the reference has grown by
    the external impulses of every step (`external`), and the root's velocity is corrected so
    that the creature's angular momentum about its centre of mass, then its linear momentum,
    equal the reference exactly: the first-order integrator's momentum error is removed at
    every step (module docstring). The bodies' velocities (cvel, from mj_comVel) are corrected
    alike."""
    cre, qpos, qvel, xpos, xmat, subcom = I[_O_CRE], I[_B_QPOS], I[_B_QVEL], I[_B_XPOS], I[_B_XMAT], I[_B_SUBCOM]
    cvel, owner = I[_B_CVEL], I[_O_OWNER]
    if I[_PROJECT] & 1 == 0:
        return
    mom = I[_S_MOM]
    for c in range(I[_NCRE]):
        momenta(buf, I, F, c, tmp)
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
            wx, wy, wz = solve3(a, b_, c_, d, e, f, det, lx, ly, lz)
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
        # the bodies' velocities (cvel: angular, then linear at the centre of mass) gain the same
        # rigid increment, as mj_comVel would find them: what world.drift reads next
        cx_, cy_, cz_ = wy * dz - wz * dy + ux, wz * dx - wx * dz + uy, wx * dy - wy * dx + uz
        for b in range(1, I[_NBODY]):
            if I[owner + b] == c:
                v = cvel + 6 * b
                buf[v] += wx
                buf[v + 1] += wy
                buf[v + 2] += wz
                buf[v + 3] += cx_
                buf[v + 4] += cy_
                buf[v + 5] += cz_
        # position: the centre of mass moves by the corrected velocity (semi-implicit Euler, as
        # MuJoCo moves a free body); the integrator's position update of the joints moved it
        # otherwise (a second-order error that does not average out), so the whole creature is
        # shifted onto the reference (this step's kinematics stay those before the shift)
        q0, dt = qpos + I[row + _K_Q0], F[_DT]
        for i in range(3):
            S[ref + 6 + i] += dt * S[ref + i] / mass
            buf[q0 + i] += S[ref + 6 + i] - buf[cx + i]


@numba.njit(nogil=True)
def external(buf, I, F, S):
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

