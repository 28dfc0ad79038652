"""What the compiled loop follows each step of a trial for its task (`Task.tracks`), and how it
moves the task's target along the task's path (`Task.path`): the seam through which a task acts
during a step without Python.

Flags (`Ticker(track=...)`), each creature's values in the state array (world.tables `_T_`):

- LOWEST: the highest its lowest box corner rose above z = 0 during the trial, m (a jump's
  height; at the start it is where the placement put that corner).
- TOWARD: how far its centre of mass travelled toward the target during the trial, m: the sum
  over steps of its displacement along the direction to the target at that step (so a target
  that moves adds nothing by itself; divided by the trial's time it is the mean speed toward it).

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
    _F_HALF,
    _K_ROOT,
    _KCOLS,
    _MOCAP,
    _NCRE,
    _NPARTS,
    _O_CRE,
    _O_PARTS,
    _P_BODY,
    _P_CRE,
    _PCOLS,
    _S_TRACK,
    _T_COM,
    _T_LOW,
    _T_TOWARD,
    _TARGET,
    _TCOLS,
    _TRACK,
)  # fmt: skip

LOWEST = 1
TOWARD = 2


@numba.njit(nogil=True)
def move_target(I, mocap_pos, path, step):
    """The target where the path has it at `step` (nothing without a path)."""
    if path.shape[0] == 0 or I[_MOCAP] < 0:
        return
    row = min(step, path.shape[0] - 1)
    for j in range(3):
        mocap_pos[I[_MOCAP], j] = path[row, j]


@numba.njit(nogil=True)
def follow(buf, I, F, S, step):
    """Update what the task tracks from the current kinematics (module docstring)."""
    flags = I[_TRACK]
    if flags == 0:
        return
    base, n_cre = I[_S_TRACK], I[_NCRE]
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
    if flags & TOWARD:
        subcom, xpos, target = I[_B_SUBCOM], I[_B_XPOS], I[_TARGET]
        for c in range(n_cre):
            root = I[I[_O_CRE] + _KCOLS * c + _K_ROOT]
            at, com = base + _TCOLS * c + _T_COM, subcom + 3 * root
            if step > 0 and target >= 0:
                dx = buf[xpos + 3 * target] - S[at]
                dy = buf[xpos + 3 * target + 1] - S[at + 1]
                dz = buf[xpos + 3 * target + 2] - S[at + 2]
                norm = math.sqrt(dx * dx + dy * dy + dz * dz)
                if norm > 0.0:
                    moved = (buf[com] - S[at]) * dx + (buf[com + 1] - S[at + 1]) * dy + (buf[com + 2] - S[at + 2]) * dz
                    S[base + _TCOLS * c + _T_TOWARD] += moved / norm
            S[at], S[at + 1], S[at + 2] = buf[com], buf[com + 1], buf[com + 2]
