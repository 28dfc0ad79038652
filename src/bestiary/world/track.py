"""What the compiled loop follows each step of a trial for its task (`Task.tracks`), and how it
moves the task's target along the task's path (`Task.path`): the seam through which a task acts
during a step without Python.

Flags (`Ticker(track=...)`), each creature's values in the state array (world.tables `_T_`):

- LOWEST: the highest its lowest box corner rose above z = 0 during the trial, m (a jump's
  height; at the start it is where the placement put that corner).
- TOWARD: how far its centre of mass travelled toward the target during the trial, m: the sum
  over steps of its displacement along the direction to the target at that step (so a target
  that moves adds nothing by itself; divided by the trial's time it is the mean speed toward it).
- DESCRIBE: its behaviour (bestiary.trial.Behaviour): the step of its first touch of the target
  (a contact MuJoCo turns into forces between one of its parts and the target body) and whether
  its centre of mass was falling faster than FALLING then, its centre of mass's lowest height,
  the steps it touched the opponent and the opponent's horizontal travel meanwhile, the steps
  it touched the target while the opponent did not (cover); the impulse it exchanged with the
  opponent, N s: the normal forces of the contacts between its parts and the opponent's, times
  the timestep, summed over steps (the same for both); the steps its root part (its first) touched
  the ground; and how far its root turned about horizontal axes, rad: the sum over steps of the
  angle between the world's vertical seen in the root's frame (the third row of its rotation R)
  at this step and at the last (u), which turning about the vertical leaves where it is; and
  those turns summed as vectors (world x, y), so that rocking back and forth cancels. The step
  took the world's vertical to w = R u: its turn is the angle atan2(|w_xy|, w_z) about the
  horizontal axis (-w_y, w_x, 0) / |w_xy|. And the target's horizontal travel, step by step,
  while the creature touched it (carried, pushed) and while nobody did after its first touch
  (loose: batted away, sliding on).

When. The loop calls `follow` after mj_step2 (world.loop), with the address of the step's
constraint forces (`efc`, mjData.efc_force: world.mjdata.struct_views): the contacts are still
those of the step's position stage, which the step's kinematics (xpos, xmat, subtree_com: mj_step2
integrates qpos but computes no kinematics) and the constraint forces belong to. A contact's
normal force with pyramidal friction cones (world.build) is the sum of its 2 (dim - 1) pyramid
edges' forces at efc_force[efc_address ...] (its one row for a frictionless contact, dim 1):
mj_contactForce's normal component. Without `efc` (0: a caller outside the loop) no impulse is
booked.

The path: with a target the task moves (a mocap body, `Ticker(path=..., mocap=...)`), the loop
sets its position to `path[step]` (the last row once past the end) before each trial step.

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import math

import numba

from bestiary.world.tables import (
    _B_SUBCOM,
    _B_XMAT,
    _B_XPOS,
    _C_DIM,
    _C_EFC,
    _C_EXCLUDE,
    _C_GEOM,
    _DT,
    _F_HALF,
    _GROUND,
    _K_ROOT,
    _KCOLS,
    _MOCAP,
    _NCRE,
    _NPARTS,
    _O_CRE,
    _O_GEOMPART,
    _O_GEOMTARGET,
    _O_PARTS,
    _P_BODY,
    _P_CRE,
    _P_ROW,
    _PCOLS,
    _S_TRACK,
    _T_AT,
    _T_CARRIED,
    _T_COM,
    _T_COVER,
    _T_FALLING,
    _T_FIRST,
    _T_GROUND,
    _T_IMPULSE,
    _T_LOOSE,
    _T_LOW,
    _T_NET,
    _T_OPP,
    _T_PUSH,
    _T_ROLL,
    _T_TOWARD,
    _T_UP,
    _T_ZMIN,
    _TARGET,
    _TCOLS,
    _TRACK,
)  # fmt: skip

LOWEST = 1
TOWARD = 2
DESCRIBE = 4
FALLING = 0.1  # m/s downward: a centre of mass falling faster at the first touch "fell onto" the target


@numba.njit(nogil=True)
def move_target(I, mocap_pos, path, step):
    """The target where the path has it at `step` (nothing without a path)."""
    if path.shape[0] == 0 or I[_MOCAP] < 0:
        return
    row = min(step, path.shape[0] - 1)
    for j in range(3):
        mocap_pos[I[_MOCAP], j] = path[row, j]


@numba.njit(nogil=True)
def follow(buf, cf, ci, ncon, I, F, S, step, efc=0):
    """Update what the task tracks from the current kinematics, contacts and, at `efc` (the
    address of mjData.efc_force, 0 for none), their forces (module docstring)."""
    flags = I[_TRACK]
    if flags == 0:
        return
    base, n_cre = I[_S_TRACK], I[_NCRE]
    if flags & DESCRIBE:
        _describe(buf, cf, ci, ncon, I, F, S, step, efc)
    if flags & LOWEST:
        xpos, xmat, parts, half = I[_B_XPOS], I[_B_XMAT], I[_O_PARTS], I[_F_HALF]
        lowest0 = lowest1 = math.inf  # each creature's lowest corner now (at most two creatures)
        for p in range(I[_NPARTS]):
            b, c = I[parts + _PCOLS * p + _P_BODY], I[parts + _PCOLS * p + _P_CRE]
            low = buf[xpos + 3 * b + 2]
            for j in range(3):  # the lowest corner: each half-extent along the axis that points down most
                low -= abs(buf[xmat + 9 * b + 6 + j]) * F[half + 3 * p + j]
            if c == 0:
                lowest0 = min(lowest0, low)
            else:
                lowest1 = min(lowest1, low)
        for c in range(n_cre):
            now = lowest0 if c == 0 else lowest1
            slot = base + _TCOLS * c + _T_LOW
            if step == 0 or now > S[slot]:
                S[slot] = now
    if flags & (TOWARD | DESCRIBE) == 0:
        return
    subcom, xpos, target = I[_B_SUBCOM], I[_B_XPOS], I[_TARGET]
    for c in range(n_cre):  # TOWARD's travel, then each centre of mass kept for the next step
        root = I[I[_O_CRE] + _KCOLS * c + _K_ROOT]
        at, com = base + _TCOLS * c + _T_COM, subcom + 3 * root
        if flags & TOWARD and step > 0 and target >= 0:
            dx = buf[xpos + 3 * target] - S[at]
            dy = buf[xpos + 3 * target + 1] - S[at + 1]
            dz = buf[xpos + 3 * target + 2] - S[at + 2]
            norm = math.sqrt(dx * dx + dy * dy + dz * dz)
            if norm > 0.0:
                moved = (buf[com] - S[at]) * dx + (buf[com + 1] - S[at + 1]) * dy + (buf[com + 2] - S[at + 2]) * dz
                S[base + _TCOLS * c + _T_TOWARD] += moved / norm
        S[at], S[at + 1], S[at + 2] = buf[com], buf[com + 1], buf[com + 2]


@numba.njit(nogil=True)
def _describe(buf, cf, ci, ncon, I, F, S, step, efc):
    """DESCRIBE's accounts for this step (before the centres of mass of the last step are replaced)."""
    base, n_cre, subcom, xmat, xpos, target = I[_S_TRACK], I[_NCRE], I[_B_SUBCOM], I[_B_XMAT], I[_B_XPOS], I[_TARGET]
    geom_part, geom_target, parts, g_col = I[_O_GEOMPART], I[_O_GEOMTARGET], I[_O_PARTS], I[_C_GEOM]
    ground, d_col, e_col = I[_GROUND], I[_C_DIM], I[_C_EFC]
    arena = cf.reshape(cf.size)  # the contact view's arena, flat: where the step's efc_force lies
    forces = (efc - cf.ctypes.data) // 8 if efc != 0 else -1  # efc_force[0]'s element in it
    target0 = target1 = touching = False  # each creature touches the target; the two touch each other
    ground0 = ground1 = False  # each creature's root part touches the ground
    pressed = 0.0  # the normal force between the two creatures, N
    for i in range(ncon):
        if ci[i, I[_C_EXCLUDE]] != 0:  # a contact MuJoCo does not turn into forces
            continue
        g1, g2 = ci[i, g_col], ci[i, g_col + 1]
        if g1 < 0 or g2 < 0:
            continue
        p1, p2 = I[geom_part + g1], I[geom_part + g2]
        c1 = I[parts + _PCOLS * p1 + _P_CRE] if p1 >= 0 else -1
        c2 = I[parts + _PCOLS * p2 + _P_CRE] if p2 >= 0 else -1
        if c1 >= 0 and c2 >= 0:
            if c1 != c2:
                touching = True
                dim, at = ci[i, d_col], forces + ci[i, e_col]
                rows = 1 if dim == 1 else 2 * (dim - 1)  # the pyramid's edges, or a frictionless contact's row
                if forces >= 0 and ci[i, e_col] >= 0 and at + rows <= arena.shape[0]:
                    for j in range(rows):
                        pressed += arena[at + j]
        elif c1 >= 0 and I[geom_target + g2] != 0 or c2 >= 0 and I[geom_target + g1] != 0:
            c = c1 if c1 >= 0 else c2
            if c == 0:
                target0 = True
            else:
                target1 = True
        elif g1 == ground or g2 == ground:
            p = p2 if g1 == ground else p1
            if p >= 0 and I[parts + _PCOLS * p + _P_ROW] == 0:  # a creature's root part on the ground
                if I[parts + _PCOLS * p + _P_CRE] == 0:
                    ground0 = True
                else:
                    ground1 = True
    for c in range(n_cre):
        row = base + _TCOLS * c
        root = I[I[_O_CRE] + _KCOLS * c + _K_ROOT]
        z = buf[subcom + 3 * root + 2]
        if step == 0 or z < S[row + _T_ZMIN]:
            S[row + _T_ZMIN] = z
        mine, theirs = (target0, target1) if c == 0 else (target1, target0)
        if mine and S[row + _T_FIRST] == 0.0:
            S[row + _T_FIRST] = step + 1.0
            falling = step > 0 and (z - S[row + _T_COM + 2]) / F[_DT] < -FALLING
            S[row + _T_FALLING] = 1.0 if falling else 0.0
        if mine and not (theirs and n_cre == 2):
            S[row + _T_COVER] += 1.0
        if ground0 if c == 0 else ground1:
            S[row + _T_GROUND] += 1.0
        up, rot = row + _T_UP, xmat + 9 * root  # the root's rotation; the world's vertical in its frame, the last step
        if step > 0:  # the step's turn about a horizontal axis: it took the vertical to w = R u_last (module docstring)
            wx = buf[rot] * S[up] + buf[rot + 1] * S[up + 1] + buf[rot + 2] * S[up + 2]
            wy = buf[rot + 3] * S[up] + buf[rot + 4] * S[up + 1] + buf[rot + 5] * S[up + 2]
            wz = buf[rot + 6] * S[up] + buf[rot + 7] * S[up + 1] + buf[rot + 8] * S[up + 2]
            sine = math.sqrt(wx * wx + wy * wy)
            angle = math.atan2(sine, wz)
            S[row + _T_ROLL] += angle
            if sine > 0.0:  # about the axis (-wy, wx, 0) / sine
                S[row + _T_NET] -= angle * wy / sine
                S[row + _T_NET + 1] += angle * wx / sine
        S[up], S[up + 1], S[up + 2] = buf[rot + 6], buf[rot + 7], buf[rot + 8]  # xmat's third row
        if target >= 0:  # the target's travel: with this creature on it, or loose after its first touch
            at, tx, ty = row + _T_AT, buf[xpos + 3 * target], buf[xpos + 3 * target + 1]
            if step > 0:
                moved = math.sqrt((tx - S[at]) ** 2 + (ty - S[at + 1]) ** 2)
                if mine:
                    S[row + _T_CARRIED] += moved
                elif not (theirs and n_cre == 2) and S[row + _T_FIRST] > 0.0:
                    S[row + _T_LOOSE] += moved
            S[at], S[at + 1] = tx, ty
        if n_cre == 2:
            S[row + _T_IMPULSE] += pressed * F[_DT]
        if touching and n_cre == 2 and step > 0:
            S[row + _T_OPP] += 1.0
            other = base + _TCOLS * (1 - c) + _T_COM
            root_o = I[I[_O_CRE] + _KCOLS * (1 - c) + _K_ROOT]
            dx = buf[subcom + 3 * root_o] - S[other]
            dy = buf[subcom + 3 * root_o + 1] - S[other + 1]
            S[row + _T_PUSH] += math.sqrt(dx * dx + dy * dy)
