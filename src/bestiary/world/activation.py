"""Effector activation (physics version 14): a motor follows its brain's command with a lag.

The brain's effector value u (clamped to [-1, 1]) is a command, not a torque: each motor's
activation a follows it as a first-order filter, da/dt = (u - a) / tau, with tau =
build.ACTIVATION_TIMECONST, as muscles (tens of milliseconds) and most creature simulators have
it. A brain that flips its command at every update cannot make its motors chatter at that rate,
the oscillation the integrator rewarded (benchmarks/PHYSICS.md, "Convergence"). The filter is
integrated exactly over each physics step, and the motor applies the activation's mean over the
step (data.ctrl), so the impulse of a held command is the same however finely the step is cut.
The activations start at 0 with every phase (world.tables.restart).

Compiled code of the loop (world.loop: how it is compiled and cached).
"""

from __future__ import annotations

import numba

from bestiary.world.tables import _ACT_KEEP, _ACT_MEAN, _B_CTRL, _K_A0, _K_A1, _K_EFF, _KCOLS, _NCRE, _O_CRE, _S_ACT


@numba.njit(nogil=True)
def drive(buf, I, F, S, fa, fb):
    """Before the step's forces: each motor's control (data.ctrl) for the step from its brain's
    effector value, and its activation at the step's end (S[_S_ACT])."""
    ctrl, act, keep, mean = I[_B_CTRL], I[_S_ACT], F[_ACT_KEEP], F[_ACT_MEAN]
    for c in range(I[_NCRE]):
        f = fa if c == 0 else fb
        row = I[_O_CRE] + _KCOLS * c
        a0, eff = I[row + _K_A0], I[row + _K_EFF]
        for j in range(I[row + _K_A1] - a0):
            u = min(max(f[eff + j], -1.0), 1.0)
            a = S[act + a0 + j]
            buf[ctrl + a0 + j] = u + (a - u) * mean
            S[act + a0 + j] = u + (a - u) * keep
