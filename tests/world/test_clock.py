"""The step's stages, the brains' clock and the motors' activation (physics version 14).

A physics step of the loop is MuJoCo's own step cut into its stages, with the projections
between the position and the velocity stage (world.loop._stages); the brains update every
`substeps` physics steps, so that refining the physics step leaves their clock alone; and a
motor follows its brain's command through a first-order activation (world.activation).
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from bestiary import contest as C
from bestiary.checks import Invalid
from bestiary.develop import develop
from bestiary.genome.drive import oscillating
from bestiary.world import build, tables
from bestiary.world.loop import ACTIVE, REPEL, Ticker

CONTROL = C.ContestConfig().control_timestep


def _bare(world):
    """A ticker of `world` without the projections: its steps are MuJoCo's alone."""
    return Ticker(world.model, world.data, world.creatures, world.brains, world.cube_body, C.ContestConfig().guard,
                  conserve_momentum=False, conserve_energy=False)  # fmt: skip


def test_without_the_projections_a_step_of_the_loop_is_mj_step_to_the_bit(kit):
    world = kit.scene(kit.limb(effector=0.0))
    kit.lower_onto_ground(world, 0, depth=5e-3)  # a contact to solve from the first step
    m, d = world.model, world.data
    d.qvel[world.creatures[0].dofs.start + 6] = 3.0
    mujoco.mj_forward(m, d)
    start = np.zeros(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(m, d, start, mujoco.mjtState.mjSTATE_INTEGRATION)
    ticker = _bare(world)
    ticker.start()
    result, steps = ticker.advance(REPEL, 0, 200)
    assert result == 0 and steps == 200
    ours = d.qpos.copy(), d.qvel.copy()
    mujoco.mj_setState(m, d, start, mujoco.mjtState.mjSTATE_INTEGRATION)
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert np.array_equal(ours[0], d.qpos) and np.array_equal(ours[1], d.qvel)


def _controls(kit, genome, timestep: float, seconds: float, activation: float) -> np.ndarray:
    """The motors' controls (data.ctrl) of every physics step of `seconds` of a creature floating
    in space, at `timestep`, with the activation time constant `activation`."""
    config = C.ContestConfig(timestep=timestep)
    world = kit.scene(genome, config=config)
    kit.in_space(world)
    kit.set_root(world, 0, (-3.0, 0.0, 2.0))
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    ticker = Ticker(m, d, world.creatures, world.brains, world.cube_body, config.guard, substeps=config.substeps,
                    activation_timeconst=activation)  # fmt: skip
    ticker.start()
    rows = []
    for k in range(round(seconds / timestep)):
        result, _ = ticker.advance(ACTIVE, k, 1)
        assert result == 0
        rows.append(d.ctrl.copy())
    return np.array(rows)


@pytest.fixture(scope="module")
def swinger(kit):
    """An arm whose motor follows a 3 Hz square wave: a command that jumps."""
    return develop(oscillating(kit.limb(limit=2.0), frequency=3.0))


def test_the_brain_updates_on_its_own_clock_whatever_the_physics_step(kit, swinger):
    # without the activation the controls are the brain's commands: held between its updates
    fine = _controls(kit, swinger, CONTROL / 4, 0.5, activation=0.0)
    coarse = _controls(kit, swinger, CONTROL, 0.5, activation=0.0)
    held = fine.reshape(-1, 4, fine.shape[1])
    assert np.array_equal(held, np.repeat(held[:, :1], 4, axis=1))  # changed only at brain updates
    assert np.array_equal(held[:, 0], coarse)  # and the same commands as at the coarse step
    assert coarse[:, 0].min() == -1.0 and coarse[:, 0].max() == 1.0  # the square wave, both ways


def test_a_motor_follows_its_command_with_the_activation_lag_and_the_same_impulse_at_any_step(kit, swinger):
    tau = build.ACTIVATION_TIMECONST
    # a command held from rest: each step applies the mean over the step of 1 - exp(-t / tau)
    held = _controls(kit, develop(kit.limb(limit=2.0, effector=10.0)), CONTROL, 0.2, activation=tau)[:, 0]
    t = CONTROL * np.arange(len(held) + 1)
    assert held == pytest.approx(1.0 - tau / CONTROL * (np.exp(-t[:-1] / tau) - np.exp(-t[1:] / tau)), rel=1e-12)
    coarse = _controls(kit, swinger, CONTROL, 0.5, activation=tau)[:, 0]
    fine = _controls(kit, swinger, CONTROL / 4, 0.5, activation=tau)[:, 0]
    # each brain update's impulse is the same at a quarter of the step (an exact filter)
    assert fine.reshape(-1, 4).mean(axis=1) == pytest.approx(coarse, abs=1e-12)
    # and a flip of the command (from -1 to 1: a jump of 2) is followed, not jumped to
    assert np.abs(np.diff(coarse)).max() <= 2.0 * (1.0 - np.exp(-CONTROL / tau)) + 1e-12


def test_the_guards_slow_checks_keep_their_period_in_simulated_time(kit):
    for dt in (CONTROL, CONTROL / 4):
        world = kit.scene(kit.box(), config=C.ContestConfig(timestep=dt))
        I = world.ticker.I
        assert I[tables._INTERVAL] * I[tables._SUBSTEPS] * dt == pytest.approx(0.1)


def test_a_timestep_must_divide_the_brains_clock():
    with pytest.raises(Invalid, match=r"timestep: 0\.003 does not divide control_timestep 0\.004"):
        C.ContestConfig(timestep=0.003)
    assert C.ContestConfig(timestep=0.001).substeps == 4
    assert C.ContestConfig(timestep=0.002, control_timestep=0.006).substeps == 3
    assert dataclasses.replace(C.ContestConfig(), timestep=0.0005).substeps == 8
