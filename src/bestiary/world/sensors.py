"""The sensors of every part (paper §5.1), written each step into the brains' sensor slots.

Sensor layout per part (genome.model): joint angles 0..2 (radians, MuJoCo's hinge qpos: 0 in
the developed pose; missing DOFs and the root read 0), contacts 3..8 for faces
+x,-x,+y,-y,+z,-z (+1 touching, -1 not), 9..11 unit direction to the target's centre (the task's:
the cube) in the part's frame (zeros when the task has none: `Ticker(target_body=-1)`), 12..14 unit direction to the
opponent's centre of mass in the part's frame (zeros when there is no opponent, in `solo`).

Contacts: every contact of a part counts (ground, the task's bodies, opponent, its own parts, and the
collision proxy against its parent or child). The face is the one whose outward normal is
closest to the contact normal expressed in the part's frame (MuJoCo's contact normal points
from geom1 to geom2: it is the outward normal of geom1's surface and minus geom2's). The
normal, not the contact point, keeps thin plates right: the corners of a plate's big face
lie on its edges too.

Mirrored parts (PartInstance.mirrored) sense a mirrored world: their photosensor y component
is negated and their +y/-y contact faces swapped. A mirrored part's frame is the mirror image
of its original's composed with a flip of local y (develop.body), so a mirrored limb reads
exactly what its original reads in the mirror-image situation.

`sense` is compiled code of the loop (world.loop: how it is compiled and cached); it reads
mjData through world.mjdata's views and the model through world.tables.
"""

from __future__ import annotations

import numba
import numpy as np

from bestiary.genome import model as _model
from bestiary.world.tables import (
    _B_QPOS,
    _B_SUBCOM,
    _B_XMAT,
    _B_XPOS,
    _C_EXCLUDE,
    _C_FRAME,
    _C_GEOM,
    _K_OPP,
    _K_SENS,
    _KCOLS,
    _NPARTS,
    _O_CRE,
    _O_GEOMPART,
    _O_PARTS,
    _P_BODY,
    _P_CRE,
    _P_MIRROR,
    _P_Q,
    _P_ROW,
    _PCOLS,
    _S_TOUCH,
    _TARGET,
)  # fmt: skip

# Constants of genome.model, as literals. The compiled loop's cache is rebuilt when a source file
# of world/ or brain.py changes (world.loop), not genome/model.py, which changes far more often;
# so a changed value there must fail here, at import, not run stale.
SENSORS_PER_PART, CONTACT_SENSOR_0, PHOTO_SENSOR_0 = 15, 3, 9
_LITERALS = ("SENSORS_PER_PART", "CONTACT_SENSOR_0", "PHOTO_SENSOR_0")


def check_literals() -> None:
    """Raise ImportError if a literal of this module differs from genome.model's constant."""
    for name in _LITERALS:
        here, there = globals()[name], getattr(_model, name)
        if here != there:
            raise ImportError(f"bestiary.world.sensors.{name} is {here} but bestiary.genome.model.{name} is "
                              f"{there}: update the literal in world/sensors.py")  # fmt: skip


check_literals()


@numba.njit(nogil=True, inline="always")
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


@numba.njit(nogil=True, inline="always")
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


@numba.njit(nogil=True)
def sense(buf, cf, ci, ncon, I, S, fa, fb):
    """Write every part's 15 sensors into its brain's float buffer."""
    n_parts = I[_NPARTS]
    xpos, xmat, qpos, subcom = I[_B_XPOS], I[_B_XMAT], I[_B_QPOS], I[_B_SUBCOM]
    parts, geom_part, cre, target = I[_O_PARTS], I[_O_GEOMPART], I[_O_CRE], I[_TARGET]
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
        if target >= 0:
            t = xpos + 3 * target
            _direction(f, at + PHOTO_SENSOR_0, buf, r, buf[t] - buf[x], buf[t + 1] - buf[x + 1],
                       buf[t + 2] - buf[x + 2], mirrored)  # fmt: skip
        else:  # no first target (a task without one)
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

