"""The simulation loop: sensors, brains, motors and guards around MuJoCo's step, compiled.

`Ticker` runs the physics steps of a phase for the creatures (and cube) of one model. One
physics step is: mj_step1 (kinematics and collisions of the current state), the momentum
projection (world.momentum), the guards (world.guard_checks), and in ACTIVE mode the energy
projection (world.drift), the sensors (world.sensors), each brain's step (two
substeps) and effectors -> data.ctrl (MuJoCo clamps them to [-1, 1], so the torque never exceeds
the motor's strength); then mj_step2 (forces, constraint solver, integration), the step's
external impulses (world.momentum), the work of its honest forces (world.energy) and of all its
forces (world.drift) are booked. Apart from the projections, mj_step1 and mj_step2 are exactly
mj_step; the split lets the brain sense the current state and act on it within the
same step. MuJoCo's warning counters are read after each of them.

Speed (the headline figure of benchmarks/contest.py): the whole loop runs compiled. numba
calls MuJoCo's C functions directly and reads mjData through views of its memory (world.mjdata)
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
from bestiary.world import drift, energy, guard_checks, guards, mjdata, momentum, sensors, tables
from bestiary.world.build import CreatureIndex
from bestiary.world.guards import ALL_BITS, BITS_PER_CREATURE, GuardConfig
from bestiary.world.tables import (
    _B_CTRL,
    _DT,
    _K_A0,
    _K_A1,
    _K_EFF,
    _KCOLS,
    _NCRE,
    _O_CRE,
    _PEAK,
    _S_KIN,
    _S_POT,
    _S_SHED,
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
                                            guard_checks)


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
    def advance(step1, step2, mulM, model, data, ncon, warn, buf, cf, ci, I, F, S, tmp, vel, fa, ia, fb, ib,
                mode, step0, n, stop, final):  # fmt: skip
        if len(tag) == 0:
            return 0, 0
        halt = ALL_BITS | stop
        dt = F[_DT]
        cre, ctrl = I[_O_CRE], I[_B_CTRL]
        if mode == ACTIVE and step0 > 0:
            drift.keep(buf, I, S, vel, True)  # the state as the last call left it, or the drift's books close
        result, done = 0, n
        for k in range(n):
            step1(model, data)
            if mjdata.warned(warn):
                result, done = WARNED, k
                break
            momentum.conserve(buf, I, F, S, step0 + k, tmp)
            if mode == ACTIVE:
                drift.correct(buf, I, F, S, tmp, step0 + k)  # before the guards: they see what is kept
            status = guard_checks.check(buf, I, F, S, mode, step0 + k)
            if status & halt:
                result, done = status, k
                break
            if mode == ACTIVE:
                sensors.sense(buf, cf, ci, ncon[0], I, S, fa, fb)
                for c in range(I[_NCRE]):
                    f, ints = (fa, ia) if c == 0 else (fb, ib)
                    _brain_step(f, ints, dt)
                    row = cre + _KCOLS * c
                    a0, eff = I[row + _K_A0], I[row + _K_EFF]
                    for j in range(I[row + _K_A1] - a0):
                        buf[ctrl + a0 + j] = f[eff + j]
            if mode != REPEL:
                energy.start_velocities(buf, I, vel)
            step2(model, data)
            if mjdata.warned(warn):
                result, done = WARNED, k + 1
                break
            momentum.external(buf, I, F, S)
            if mode != REPEL:
                energy.work(buf, I, F, S, vel)
            if mode == ACTIVE:
                drift.book(mulM, model, data, buf, I, F, S, vel)
        if final and done == n and result == 0:
            step1(model, data)  # the final state's kinematics, for its guards
            if mjdata.warned(warn):
                result = WARNED
            else:
                momentum.conserve(buf, I, F, S, step0 + n, tmp)
                if mode == ACTIVE:
                    drift.correct(buf, I, F, S, tmp, step0 + n)
                result = guard_checks.check(buf, I, F, S, mode, step0 + n)
        if mode == ACTIVE:
            drift.keep(buf, I, S, vel, False)
        return result, done

    @numba.njit(cache=True)
    def world_energy(buf, I, F, S):
        if len(tag) == 0:
            return 0.0
        return energy.energy(buf, I, F, S)

    return advance, world_energy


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
    """The simulation loop for the creatures (and cube) of one model.

    `start()` begins a phase (zero motor work, energies, anchors); `advance(mode, step0, n)`
    runs physics steps step0 .. step0+n-1 of the phase (module docstring) and returns
    (result, steps taken): the guard bits of each creature (`bits(result, c)`) and the REST,
    STILL and WARNED flags; it stops at the first guard bit or `stop` flag, before the step
    in which it was found. `final=True` then checks the final state too. `brains[c]` is
    creature c's brain; it is stepped only in ACTIVE mode. `conserve_momentum` and
    `conserve_energy` switch the two projections (world.momentum, world.drift) off, for audits.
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
        conserve_energy: bool = True,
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
        if mjdata.STEPS is None:
            raise RuntimeError(f"cannot load MuJoCo's library from {os.path.dirname(mujoco.__file__)}")
        struct = mjdata.struct_views(data)
        if struct is None:
            raise RuntimeError(f"mujoco {mujoco.__version__}: cannot locate mjData.ncon; the struct layout changed")
        self._struct = struct
        arrays = [_brain_arrays(b) for b in brains] + [_brain_arrays(None)] * (2 - len(creatures))
        (self.fa, self.ia, _, _), (self.fb, self.ib, _, _) = arrays[0], arrays[1]
        self.I, self.F, self.S = tables.pack(
            model, creatures, [(a[2], a[3]) for a in arrays[: len(creatures)]], cube_body, guard, offsets, columns,
            still_distance, still_seconds, relax_rest, relax_settle, conserve_momentum, conserve_energy)  # fmt: skip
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

    def drift_shed(self) -> np.ndarray:
        """The kinetic energy each creature's energy projection has removed in the phase so far, J
        (world.drift): the integrator's own energy error, taken back."""
        at = self.I[_S_SHED]
        return self.S[at : at + len(self.creatures)].copy()

    def advance(self, mode: int, step0: int, n: int, stop: int = 0, final: bool = False) -> tuple[int, int]:
        """Run up to n physics steps (class docstring); (result, steps taken)."""
        ncon, warn = self._struct
        result, done = _advance(*mjdata.STEPS, self.model._address, self.data._address, ncon, warn,
                                self.buf, self.cf, self.ci, self.I, self.F, self.S, self._tmp, self._vel, self.fa, self.ia,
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
        return (result >> (BITS_PER_CREATURE * creature)) & ((1 << BITS_PER_CREATURE) - 1)

