"""The words Python and the compiled loop exchange: phase modes, result flags, and the tables.

The compiled code (world.sensors, world.energy, world.momentum, world.guard_checks, driven by
world.loop) reads everything it needs about a model from three flat arrays that `pack` builds
once per `Ticker`: an int table I, a float table F and a state array S. I starts with a header
(`_NPARTS` .. `_PROJECT`): sizes, offsets into the flat view of mjData's buffer (`_B_`, in the
order of `BUFFER_FIELDS`), contact columns (`_C_`), and where each sub-table starts in I
(`_O_`), in F (`_F_`) and in S (`_S_`). F starts with its own header (`_DT` .. `_ACT_MEAN`, then
each float threshold of GuardConfig at `threshold(name)`), S with `_ANCHOR_STEP` and `_PEAK`. The slot names keep their leading underscore: they are the
compiled code's own vocabulary, not the package's API.

A loop result holds creature c's guard bits at bits 8c..8c+7 (world.guards.ALL_BITS) and the
flags REST, STILL and WARNED above them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

import mujoco
import numpy as np

from bestiary.world.build import CreatureIndex
from bestiary.world.guards import ALL_BITS, GuardConfig

# Modes of a phase
REPEL = 0  # passive, motion guards only (viability: parts pushing apart release energy)
PASSIVE = 1  # passive, plus the passive energy guard and rest detection (relaxation)
ACTIVE = 2  # sensors, brains and motors, plus the energy balance and stillness (contest)

# Flags of a result beyond the per-creature guard bits
REST = ALL_BITS + 1  # every creature at rest (PASSIVE)
STILL = REST << 1  # no box corner moved `still_distance` in `still_seconds` (ACTIVE)
WARNED = REST << 2  # MuJoCo raised a warning (see guards.warning_reason)

# int table header: sizes, then offsets into mjData's buffer view, contact columns, and where
# each sub-table starts in the int table (_O_), float table (_F_) and state array (_S_)
(_NPARTS, _NCRE, _NBODY, _NV, _TARGET, _INTERVAL, _STILL_STEPS, _SETTLE, _SUBSTEPS, _NOTHER,
 _B_QPOS, _B_QVEL, _B_XPOS, _B_XMAT, _B_SUBCOM, _B_QFRC, _B_CTRL, _B_XIPOS, _B_XIMAT, _B_CVEL,
 _B_QCON, _B_QAPP, _B_XFRC, _B_QPAS, _B_QDMP, _B_QBIAS,
 _C_GEOM, _C_EXCLUDE, _C_FRAME, _C_DIM, _C_EFC,
 _O_PARTS, _O_GEOMPART, _O_CRE, _O_OWNER, _O_ROOTID, _O_OTHER, _O_GEOMTARGET,
 _F_BMASS, _F_BINERTIA, _F_HALF, _F_CMASS, _F_ARMATURE, _F_DAMPING, _F_REACH,
 _S_WORK, _S_MOTOR, _S_OWN0, _S_KIN, _S_POT, _S_QUIET, _S_ANCHOR, _S_TOUCH, _S_MOM, _S_LOW, _S_DEEP, _S_HELD,
 _S_INTEG, _S_XLOW, _S_SHED, _S_ACT, _S_CWORK, _S_TRACK,
 _PROJECT, _TRACK, _MOCAP, _GROUND, _IHEADER) = range(68)  # fmt: skip
# what the loop tracks each step of a trial for the task (world.track), per creature in S at
# _S_TRACK + _TCOLS * c: the highest its lowest corner rose, its travel toward the target, its
# centre of mass at the last step (3); and its behaviour (world.track.DESCRIBE): the step after
# its first touch of the target (0: none), 1 if it was falling then, its centre of mass's lowest
# height, the steps it touched the opponent, the opponent's horizontal travel meanwhile, the
# steps it touched the target while the opponent did not, the impulse of the normal contact
# forces between it and the opponent (N s), the steps its root part touched the ground, how far
# its root turned about horizontal axes (rad), the sum of those turns as world vectors (2: x, y,
# rad), the world's vertical in its root's frame at the last step (3), the target's horizontal
# travel while it touched the target (m) and while nobody did after its first touch (m), and the
# target's horizontal position at the last step (2)
(_T_LOW, _T_TOWARD, _T_COM, _T_FIRST, _T_FALLING, _T_ZMIN, _T_OPP, _T_PUSH, _T_COVER, _T_IMPULSE, _T_GROUND,
 _T_ROLL, _T_NET, _T_UP, _T_CARRIED, _T_LOOSE, _T_AT, _TCOLS) = 0, 1, 2, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 16, 19, 20, 21, 23  # fmt: skip
_C_DIST = 0  # the contact view's column of `dist` (world.mjdata.contact_views starts at it)
# part table columns
_P_BODY, _P_CRE, _P_ROW, _P_MIRROR, _P_Q, _PCOLS = 0, 1, 2, 3, 4, 7
# creature table columns
_K_Q0, _K_Q1, _K_V0, _K_V1, _K_A0, _K_A1, _K_OPP, _K_SENS, _K_EFF, _K_ROOT, _KCOLS = range(11)
# float table header: the loop's own values, then every float threshold of GuardConfig by name
(_DT, _STILL, _REST, _GRAVITY, _GRAVITY_NOW, _CONTROL_DT, _ACT_KEEP, _ACT_MEAN, _F_THRESHOLDS) = range(9)  # fmt: skip
THRESHOLDS = tuple(f.name for f in fields(GuardConfig) if f.type in (float, "float"))
_THRESHOLD = {name: _F_THRESHOLDS + k for k, name in enumerate(THRESHOLDS)}
_FHEADER = _F_THRESHOLDS + len(THRESHOLDS)


def threshold(name: str) -> int:
    """The float table's slot of the GuardConfig threshold `name` (a guard's check reads F[slot])."""
    return _THRESHOLD[name]


_MAXSPEED, _MAXSPIN, _MAXKIN, _PASSIVE = (threshold(n) for n in ("max_speed", "max_spin", "max_kinetic",
                                                                  "passive_tolerance"))
_BALANCE, _FRACTION, _MAXDEPTH = (threshold(n) for n in ("balance_tolerance", "balance_fraction", "max_penetration"))
_DRIFT, _PUMP = threshold("integrator_drift"), threshold("constraint_tolerance")
# state header
# _OUTSIDE: world.drift.keep; _CPEAK: the constraint audit's largest net work, J/kg (world.guard_checks)
_ANCHOR_STEP, _PEAK, _OUTSIDE, _CPEAK, _SHEADER = 0, 1, 2, 3, 4

# the mjData arrays of the flat buffer view, in the order of the _B_ slots
BUFFER_FIELDS = ("qpos", "qvel", "xpos", "xmat", "subtree_com", "qfrc_actuator", "ctrl", "xipos",
                 "ximat", "cvel", "qfrc_constraint", "qfrc_applied", "xfrc_applied", "qfrc_passive", "qfrc_damper",
                 "qfrc_bias")  # fmt: skip


def pack(
    model: mujoco.MjModel,
    creatures: Sequence[CreatureIndex],
    brain_slots: Sequence[tuple[int, int]],
    target_body: int,
    guard: GuardConfig,
    offsets: dict[str, int],
    columns: dict[str, int],
    still_distance: float,
    still_seconds: float,
    relax_rest: float,
    relax_settle: float,
    conserve_momentum: bool,
    conserve_energy: bool,
    substeps: int,
    activation_timeconst: float,
    track: int = 0,
    mocap: int = -1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tables (I, F, S) of one model's creatures (one or two, checked by the caller).

    substeps: physics steps per brain update (the brain's clock is substeps x the model's
    timestep); activation_timeconst: the effectors' first-order activation, s (0: none);
    track: what world.track follows each step of a trial (its flags); mocap: the target's mocap
    index when the task moves it along a path (-1: none).

    brain_slots[c]: where creature c's sensors and effectors start in its brain's float buffer;
    offsets: each BUFFER_FIELDS array's offset in the flat view of mjData's buffer; columns:
    the contact view's "geom", "exclude", "frame", "dim" and "efc_address" columns (world.mjdata).
    The ground is the geom named "ground" (world.build.add_ground; -1 in a scene without one).
    """
    dt = float(model.opt.timestep)
    n_cre = len(creatures)
    n_parts = sum(c.n_parts for c in creatures)
    parts: list[list[int]] = []
    table: list[list[int]] = []
    owner = np.full(model.nbody, -1, dtype=np.int64)
    geom_part = np.full(model.ngeom, -1, dtype=np.int64)
    for k, c in enumerate(creatures):
        sens0, eff0 = brain_slots[k]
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

    # the DOFs of moving bodies no creature owns (a task's, the cube): the constraint audit counts them in
    # the world's total (guard_checks)
    mine = np.zeros(model.nv, bool)
    for c in creatures:
        mine[c.dofs] = True
    other_dofs = np.flatnonzero(~mine).astype(np.int64)
    geom_target = (model.geom_bodyid == target_body).astype(np.int64) if target_body >= 0 else np.zeros(model.ngeom, np.int64)
    sections_i = [np.array(parts, np.int64).ravel(), geom_part, np.array(table, np.int64).ravel(),
                  owner, model.body_rootid.astype(np.int64), other_dofs, geom_target]  # fmt: skip
    header = np.zeros(_IHEADER, np.int64)
    header[_NPARTS], header[_NCRE], header[_NBODY], header[_NV] = n_parts, n_cre, model.nbody, model.nv
    header[_TARGET] = max(int(target_body), -1)  # -1: no first photosensor target, it reads zeros
    header[_INTERVAL] = guard.interval
    header[_PROJECT] = int(conserve_momentum) | 2 * int(conserve_energy)  # world.momentum, world.drift
    header[_TRACK], header[_MOCAP] = track, mocap
    header[_STILL_STEPS] = round(still_seconds / dt)
    header[_SUBSTEPS] = substeps
    header[_NOTHER] = len(other_dofs)
    header[_SETTLE] = max(1, int(np.ceil(relax_settle / (guard.interval * substeps * dt))))
    for slot, name in zip(range(_B_QPOS, _B_QBIAS + 1), BUFFER_FIELDS):
        header[slot] = offsets[name]
    header[_C_GEOM], header[_C_EXCLUDE], header[_C_FRAME] = columns["geom"], columns["exclude"], columns["frame"]
    header[_C_DIM], header[_C_EFC] = columns["dim"], columns["efc_address"]
    header[_GROUND] = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")  # -1: none
    at = _IHEADER
    for slot, section in zip(range(_O_PARTS, _O_GEOMTARGET + 1), sections_i):
        header[slot] = at
        at += len(section)

    half = np.concatenate([c.half_size.ravel() for c in creatures])
    sections_f = [model.body_mass.astype(float), model.body_inertia.astype(float).ravel(), half,
                  np.array([c.mass for c in creatures]), model.dof_armature.astype(float),
                  model.dof_damping.astype(float), np.linalg.norm(half.reshape(-1, 3), axis=1)]  # fmt: skip
    f_head = np.zeros(_FHEADER)
    f_head[_DT] = dt
    for name, slot in _THRESHOLD.items():
        f_head[slot] = getattr(guard, name)
    f_head[_STILL], f_head[_REST] = still_distance, relax_rest
    f_head[_CONTROL_DT] = substeps * dt
    if activation_timeconst > 0.0:  # the exact first-order filter over one step: kept share, and its mean
        keep = float(np.exp(-dt / activation_timeconst))
        f_head[_ACT_KEEP], f_head[_ACT_MEAN] = keep, activation_timeconst / dt * (1.0 - keep)
    f_head[_GRAVITY] = f_head[_GRAVITY_NOW] = -float(model.opt.gravity[2])
    at_f = _FHEADER
    for slot, section in zip(range(_F_BMASS, _F_REACH + 1), sections_f):
        header[slot] = at_f
        at_f += len(section)

    # LOW, then DEEP and HELD per part (the held-interpenetration guard follows parts), then INTEG,
    # XLOW, SHED, ACT per actuator (the effectors' activations), CWORK (the constraints' work
    # on each creature, then on the other moving bodies) and TRACK (world.track)
    sizes = [n_cre] * 6 + [24 * n_parts, 6 * n_parts, 9 * n_cre] + [n_cre] + [n_parts] * 2 + [n_cre] * 3 + [model.nu, n_cre + 1] + [_TCOLS * n_cre]
    at_s = _SHEADER
    for slot, size in zip(range(_S_WORK, _S_TRACK + 1), sizes):
        header[slot] = at_s
        at_s += size
    return np.concatenate([header, *sections_i]), np.concatenate([f_head, *sections_f]), np.zeros(at_s)


def restart(model: mujoco.MjModel, creatures: Sequence[CreatureIndex], I: np.ndarray, F: np.ndarray,
            S: np.ndarray) -> None:  # fmt: skip
    """Begin a phase in the tables: zero the state (motor work, energies, anchors, momentum
    references; the next step is step 0); gravity as the model's flags have it now, and masses
    as the model has them now (a caller may have changed them since `pack`)."""
    S[:] = 0.0
    off = model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    F[_GRAVITY_NOW] = 0.0 if off else F[_GRAVITY]
    n_cre = len(creatures)
    F[I[_F_BMASS] : I[_F_BMASS] + model.nbody] = model.body_mass
    F[I[_F_BINERTIA] : I[_F_BINERTIA] + 3 * model.nbody] = model.body_inertia.ravel()
    F[I[_F_CMASS] : I[_F_CMASS] + n_cre] = [model.body_subtreemass[c.root] for c in creatures]
