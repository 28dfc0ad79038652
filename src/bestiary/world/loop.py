"""The simulation loop: sensors, brains, motors and guards around MuJoCo's step, compiled.

`Ticker` runs the physics steps of a phase for the creatures (and the task's bodies) of one model;
`target_body` is the body their photosensors' first colour points at (the task's target, -1 for none). One
physics step is MuJoCo's step cut into its stages (`_stages`): the position stage
(mj_fwdPosition: kinematics, collisions, the constraints), the momentum projection
(world.momentum) and in ACTIVE mode the energy projection (world.drift) onto the velocities,
the velocity stage (mj_fwdVelocity: so the contact solver, the damping and the bias forces see
the projected velocities), the guards (world.guard_checks); then in ACTIVE mode, every
`substeps` physics steps, the sensors (world.sensors) and each brain's update (two substeps of
the brains' clock, `ContestConfig.control_timestep`), and at every step the motors'
activation (world.activation) -> data.ctrl; then mj_step2 (forces, constraint solver,
integration), and in ACTIVE mode what the task tracks (world.track: after mj_step2, so that the
step's contact forces are there for the contacts of its position stage), the step's external
impulses (world.momentum), the work of its honest forces and constraints (world.energy) and of
all its forces (world.drift) are booked. Without the projections the stages are exactly mj_step
(tests/world/test_clock.py). MuJoCo's warning counters are read after the stages and after
mj_step2.

Speed (the headline figure of benchmarks/contest.py): the whole loop runs compiled. numba
calls MuJoCo's C functions by address (world.mjdata) and reads mjData through views of its memory
and the model through the tables of world.tables; the brains step inside the loop through
bestiary.brain's compiled kernel. Python runs only between phases and, when a caller watches
or records, between frames.

Compilation and numba's cache. A compiled function's on-disk cache is keyed on its own source
file: code it calls in other files is stored inside it, and the constants it reads are frozen
into it, but a change to those files does not invalidate it. So only the two entry points here
(`advance`, and `energy` for `Ticker.energies`) are cached, and they are made by
`_make_entries(tag)`, where `tag` hashes the sources of every module compiled into them
(`COMPILED_MODULES`): a closure variable, which numba's cache key includes, so any change there
rebuilds them. The compiled code of those modules is not cached itself (`cache=False`): it is
compiled only when an entry is (a cache miss), or when Python calls it directly, and so is
never stale. A warm cache compiles nothing (tests/world/test_loop.py checks the rule).
"""

from __future__ import annotations

import hashlib
import inspect
import os
from collections.abc import Sequence
from types import ModuleType

import mujoco
import numba
import numpy as np

from bestiary import brain as _brain_module
from bestiary.brain import Brain
from bestiary.brain import step_kernel as _brain_step  # the brain's compiled kernel
from bestiary.genome.model import SENSORS_PER_PART
from bestiary.world import activation, drift, energy, guard_checks, guards, mjdata, momentum, sensors, tables, track
from bestiary.world.build import ACTIVATION_TIMECONST, CreatureIndex
from bestiary.world.guards import ALL_BITS, BITS_PER_CREATURE, GuardConfig
from bestiary.world.tables import (
    _CONTROL_DT,
    _CPEAK,
    _NCRE,
    _PEAK,
    _PROJECT,
    _S_CWORK,
    _S_KIN,
    _S_POT,
    _S_SHED,
    _SUBSTEPS,
    ACTIVE,
    PASSIVE,
    REPEL,
    REST,
    STILL,
    WARNED,
)  # fmt: skip

__all__ = ["ACTIVE", "PASSIVE", "REPEL", "REST", "STILL", "WARNED", "Ticker"]

# every module whose compiled code or constants the entries hold (this one is numba's own key)
COMPILED_MODULES: tuple[ModuleType, ...] = (_brain_module, guards, tables, mjdata, sensors, energy, momentum, drift,
                                            guard_checks, activation, track)


def source_tag(modules: Sequence[ModuleType]) -> str:
    """A hash of the modules' sources: the entries' cache key (module docstring)."""
    digest = hashlib.sha256()
    for module in modules:
        digest.update(module.__name__.encode())
        digest.update(inspect.getsource(module).encode())
    return digest.hexdigest()


def _make_entries(tag: str):
    """The compiled loop and the energy of `Ticker.energies`, cached under `tag` (module
    docstring; referencing `tag` makes it a closure variable of each)."""

    @numba.njit(cache=True)
    def advance(fns, model, data, ncon, warn, efc, buf, cf, ci, I, F, S, tmp, vel, fa, ia, fb, ib, mocap, path,
                mode, step0, n, stop, final):  # fmt: skip
        if len(tag) == 0:
            return 0, 0
        halt = ALL_BITS | stop
        cdt, substeps = F[_CONTROL_DT], I[_SUBSTEPS]
        if mode == ACTIVE and step0 > 0:
            drift.keep(buf, I, S, vel, True)  # the state as the last call left it, or the drift's books close
        result, done = 0, n
        for k in range(n):
            step = step0 + k
            if mode == ACTIVE:
                track.move_target(I, mocap, path, step)  # the task's path, if it has one
            status = _stages(fns, model, data, ncon, warn, buf, cf, ci, I, F, S, tmp, mode, step)
            if status & halt:
                result, done = status, k
                break
            if mode == ACTIVE:
                if step % substeps == 0:  # the brains' clock: every `substeps` physics steps
                    sensors.sense(buf, cf, ci, ncon[0], I, S, fa, fb)
                    for c in range(I[_NCRE]):
                        _brain_step(fa if c == 0 else fb, ia if c == 0 else ib, cdt)
                activation.drive(buf, I, F, S, fa, fb)
            if mode != REPEL:
                energy.start_velocities(buf, I, vel)
            mjdata.call2(fns[mjdata.FN_STEP2], model, data)
            if mjdata.warned(warn):
                result, done = WARNED, k + 1
                break
            if mode == ACTIVE:  # what the task tracks, if anything: the step's contacts with their forces
                track.follow(buf, cf, ci, ncon[0], I, F, S, step, efc[0])
            momentum.external(buf, I, F, S)
            if mode != REPEL:
                energy.work(buf, I, F, S, vel)
            if mode == ACTIVE:
                drift.book(fns[mjdata.FN_MULM], model, data, buf, I, F, S, vel)
        if final and done == n and result == 0:
            result = _stages(fns, model, data, ncon, warn, buf, cf, ci, I, F, S, tmp, mode, step0 + n)  # its guards
        if mode == ACTIVE:
            drift.keep(buf, I, S, vel, False)
        return result, done

    @numba.njit(cache=True)
    def world_energy(buf, I, F, S):
        if len(tag) == 0:
            return 0.0
        return energy.energy(buf, I, F, S)

    return advance, world_energy


@numba.njit(nogil=True)
def _stages(fns, model, data, ncon, warn, buf, cf, ci, I, F, S, tmp, mode, step):
    """The first half of a physics step, and the guards on what it computed: MuJoCo's position
    stage, the projections (world.momentum, world.drift) onto the velocities, then MuJoCo's
    velocity stage, which therefore sees the projected velocities (the contact solver's reference,
    damping and bias forces). mj_step1 is these stages without the projections. Guard bits and
    flags (WARNED for a MuJoCo warning)."""
    mjdata.call2(fns[mjdata.FN_CHECKPOS], model, data)
    mjdata.call2(fns[mjdata.FN_CHECKVEL], model, data)
    mjdata.call2(fns[mjdata.FN_FWDPOSITION], model, data)
    if mjdata.warned(warn):
        return WARNED
    if I[_PROJECT] != 0:
        mjdata.call2(fns[mjdata.FN_COMVEL], model, data)  # the bodies' velocities, for the momenta
        momentum.conserve(buf, I, F, S, step, tmp)  # corrects them too
        if mode == ACTIVE and I[_PROJECT] & 2:
            drift.correct(buf, I, F, S, tmp, step)
    mjdata.call2(fns[mjdata.FN_FWDVELOCITY], model, data)
    if mjdata.warned(warn):
        return WARNED
    return guard_checks.check(buf, cf, ci, ncon[0], I, F, S, mode, step)


_advance, _energy = _make_entries(source_tag(COMPILED_MODULES))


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
    sensors = (mjdata.address(brain.sensors) - mjdata.address(f)) // 8 if brain.sensors.size else 0
    effectors = (mjdata.address(brain.effectors) - mjdata.address(f)) // 8 if brain.effectors.size else 0
    return f, ints, sensors, effectors


class Ticker:
    """The simulation loop for the creatures (and the task's bodies) of one model.

    `start()` begins a phase (zero motor work, energies, anchors); `advance(mode, step0, n)`
    runs physics steps step0 .. step0+n-1 of the phase (module docstring) and returns
    (result, steps taken): the guard bits of each creature (`bits(result, c)`) and the REST,
    STILL and WARNED flags; it stops at the first guard bit or `stop` flag, before the step
    in which it was found. `final=True` then checks the final state too. `brains[c]` is
    creature c's brain; it is stepped only in ACTIVE mode, every `substeps` physics steps.
    `conserve_momentum` and `conserve_energy` switch the two projections (world.momentum,
    world.drift) off, for audits; `activation_timeconst` (s) is the motors' activation lag
    (world.activation; 0: none, for audits). `track` (world.track's flags) says what the trial
    follows for the task (`tracked()`; the cube's behaviour: `described()`, `described_body()`),
    and `path` ((steps, 3) positions, m) moves the target, the mocap body `mocap`, step by step
    in ACTIVE mode.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        creatures: Sequence[CreatureIndex],
        brains: Sequence[Brain],
        target_body: int,
        guard: GuardConfig,
        still_distance: float = 0.01,
        still_seconds: float = 1.0,
        relax_rest: float = 1e-3,
        relax_settle: float = 0.2,
        conserve_momentum: bool = True,
        conserve_energy: bool = True,
        substeps: int = 1,
        activation_timeconst: float = ACTIVATION_TIMECONST,
        track: int = 0,
        path: np.ndarray | None = None,
        mocap: int = -1,
    ) -> None:
        if not 1 <= len(creatures) <= 2 or len(brains) != len(creatures):
            raise ValueError("creatures: one or two, with one brain each")
        for k, b_ in enumerate(brains):
            if b_ is None:
                raise ValueError(f"brains[{k}]: None; every creature needs a brain")
        for k, (c, b_) in enumerate(zip(creatures, brains)):
            n_act = c.actuators.stop - c.actuators.start
            if b_.sensors.shape != (c.n_parts, SENSORS_PER_PART):
                raise ValueError(f"brains[{k}].sensors: shape {b_.sensors.shape} does not fit {c.n_parts} parts")
            if b_.effectors.shape != (n_act,):
                raise ValueError(f"brains[{k}].effectors: shape {b_.effectors.shape} does not fit {n_act} motors")
        mjdata.quiet_mujoco()
        self.model, self.data = model, data
        self.creatures = tuple(creatures)
        self.buf, offsets = mjdata.buffer_view(data, tables.BUFFER_FIELDS)
        self.cf, self.ci, columns = mjdata.contact_views(data)
        if mjdata.FUNCTIONS is None:
            raise RuntimeError(f"cannot load MuJoCo's library from {os.path.dirname(mujoco.__file__)}")
        struct = mjdata.struct_views(data)
        if struct is None:
            raise RuntimeError(f"mujoco {mujoco.__version__}: cannot locate mjData.ncon or mjData.efc_force; "
                               "the struct layout changed")
        self._struct = struct
        arrays = [_brain_arrays(b) for b in brains] + [_brain_arrays(None)] * (2 - len(creatures))
        (self.fa, self.ia, _, _), (self.fb, self.ib, _, _) = arrays[0], arrays[1]
        self.I, self.F, self.S = tables.pack(
            model, creatures, [(a[2], a[3]) for a in arrays[: len(creatures)]], target_body, guard, offsets, columns,
            still_distance, still_seconds, relax_rest, relax_settle, conserve_momentum, conserve_energy, substeps,
            activation_timeconst, track, mocap if path is not None else -1)  # fmt: skip
        self._mocap = data.mocap_pos
        self._path = np.zeros((0, 3)) if path is None else np.ascontiguousarray(path, dtype=np.float64)
        self._tmp = np.zeros(15)  # scratch of the momentum projection
        # the joint velocities at a step's start (world.energy.work), then world.drift's scratch
        # and its copy of the state a call left
        self._vel = np.zeros(4 * model.nv + model.nq)

    def start(self) -> None:
        """Begin a phase: zero the motor work, energies, anchors and momentum references (the
        next step is step 0); gravity as the model's flags have it now."""
        tables.restart(self.model, self.creatures, self.I, self.F, self.S)

    def balance_peak(self) -> float:
        """The largest rise of any creature's energy balance in the phase so far (energy gained
        beyond the work of the honest forces on it), J per kg of its own mass: how close the
        phase came to the guard."""
        return float(self.S[_PEAK])

    def constraint_work(self) -> np.ndarray:
        """The net work contacts and joint limits did on each creature in the phase so far, J
        (negative: they took energy out, as contacts and limits do)."""
        at = self.I[_S_CWORK]
        return self.S[at : at + len(self.creatures)].copy()

    def pump_peak(self) -> float:
        """The constraint audit's largest net work in the phase so far, J per kg (world.guards):
        how close the phase came to `constraint_tolerance`."""
        return float(self.S[_CPEAK])

    def changed_outside(self) -> bool:
        """Whether the state was changed outside the loop since the phase's last steps (world.drift
        notices it and starts its books anew): a caller tampering with qpos or qvel, as a lift test
        does; an honest contest never does."""
        return bool(self.S[tables._OUTSIDE])

    def momentum_reference(self, creature: int) -> tuple[np.ndarray, np.ndarray]:
        """The linear and angular momentum (kg m/s, kg m^2/s) the momentum projection holds
        creature `creature` to now: what gravity and its contacts have given it (world.momentum)."""
        at = self.I[tables._S_MOM] + 9 * creature
        return self.S[at : at + 3].copy(), self.S[at + 3 : at + 6].copy()

    def tracked(self) -> np.ndarray:
        """What the trial so far tracked for the task (world.track), per creature: (the highest its
        lowest corner rose, m; its travel toward the target, m)."""
        return self._track_rows()[:, [tables._T_LOW, tables._T_TOWARD]].copy()

    def described(self) -> np.ndarray:
        """world.track.DESCRIBE's accounts of the trial so far, per creature: (the step after its
        first touch of the target, 0 for none; 1 if it was falling then; its centre of mass's
        lowest height, m; steps touching the opponent; the opponent's horizontal travel
        meanwhile, m; steps touching the target while the opponent did not)."""
        return self._track_rows()[:, tables._T_FIRST : tables._T_COVER + 1].copy()

    def described_body(self) -> np.ndarray:
        """world.track.DESCRIBE's accounts of the trial so far of how each creature's body met the
        others and turned, per creature: (the impulse of the normal contact forces between it and
        the opponent, N s; steps its root part touched the ground; how far its root turned about
        horizontal axes, rad; the sum of those turns as world vectors, x and y, rad)."""
        return self._track_rows()[:, tables._T_IMPULSE : tables._T_NET + 2].copy()

    def described_target(self) -> np.ndarray:
        """world.track.DESCRIBE's accounts of the trial so far of how the target moved, per
        creature: (its horizontal travel while the creature touched it, m; while nobody touched it
        after the creature's first touch, m)."""
        return self._track_rows()[:, tables._T_CARRIED : tables._T_LOOSE + 1].copy()

    def _track_rows(self) -> np.ndarray:
        at, n = self.I[tables._S_TRACK], len(self.creatures)
        return self.S[at : at + tables._TCOLS * n].reshape(n, tables._TCOLS)

    def drift_shed(self) -> np.ndarray:
        """The kinetic energy each creature's energy projection has removed in the phase so far, J
        (world.drift): the integrator's own energy error, taken back."""
        at = self.I[_S_SHED]
        return self.S[at : at + len(self.creatures)].copy()

    def advance(self, mode: int, step0: int, n: int, stop: int = 0, final: bool = False) -> tuple[int, int]:
        """Run up to n physics steps (class docstring); (result, steps taken)."""
        ncon, warn, efc = self._struct
        result, done = _advance(mjdata.FUNCTIONS, self.model._address, self.data._address, ncon, warn, efc,
                                self.buf, self.cf, self.ci, self.I, self.F, self.S, self._tmp, self._vel, self.fa, self.ia,
                                self.fb, self.ib, self._mocap, self._path, mode, step0, n, stop, final)  # fmt: skip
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
        return (result >> (BITS_PER_CREATURE * creature)) & ((1 << BITS_PER_CREATURE) - 1)

