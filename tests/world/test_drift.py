"""Energy projection (world.drift): the integrator's own energy error is taken back, momentum kept.

Semi-implicit Euler makes energy from nowhere when a creature whips its limbs (M(q) changes
within a step). The loop books each creature's drift, its energy change beyond the work of
every force on it, and removes what exceeds `GuardConfig.integrator_drift` from its internal
motion. These tests show the error exists (the balance catches honest creatures without the
projection), that the projection removes it without touching momentum, and that energy from
a force is still the balance's to catch.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from bestiary.contest import ContestConfig
from bestiary.genome import io
from bestiary.world import drift, guards, tables
from bestiary.world.guards import GuardConfig
from bestiary.world.loop import ACTIVE, Ticker

LEAK = guards.reason(guards.ENERGY_LEAK)
UNPROJECTED = ContestConfig(guard=GuardConfig(integrator_drift=1e6))  # drift never removed


def _fed_pair():
    """Two random creatures driven by saturated square waves (honesty.py's oscillator pair 51 of
    100): the integrator gives the second so much energy that the balance, unprojected, caught it
    after 0.68 s."""
    data = Path(__file__).resolve().parents[1] / "data"
    return io.load(data / "fed-opponent.json"), io.load(data / "fed.json")


def _contest(kit, a, b, config, on_step=None):
    """run_contest of a and b, `on_step(arena, data)` after every step, and the Ticker it ran with."""
    worlds: list = []
    hook = None if on_step is None else lambda m, d, k: on_step(worlds[-1], d)
    result, _ = kit.played(a, b, config, hook, worlds)
    return result, worlds[-1].ticker


def test_without_the_projection_the_integrator_feeds_an_honest_creature(kit):
    a, b = _fed_pair()
    r, _ = _contest(kit, a, b, UNPROJECTED)
    assert r.disqualified == (None, LEAK) and r.sim_time < 0.75 * UNPROJECTED.seconds


def test_the_projection_takes_the_integrators_energy_back_and_the_creature_plays_on(kit):
    a, b = _fed_pair()
    r, ticker = _contest(kit, a, b, ContestConfig())
    assert r.disqualified == (None, None) and r.ended == "time"
    mass = ticker.F[ticker.I[tables._F_CMASS] + 1]
    assert ticker.drift_shed()[1] / mass > 2.0 * GuardConfig().balance_tolerance  # J/kg taken back over 8 s
    # what the balance saw stayed within the drift allowed, one step's error apart
    assert ticker.balance_peak() < GuardConfig().integrator_drift + 0.25


def test_the_drifts_books_and_the_balances_agree_when_no_force_is_applied(kit):
    # two bookkeepings of the same steps: the balance credits each honest force, the drift takes
    # every force's work from MuJoCo's mass matrix; without applied forces they must agree, shed
    # steps included (where the joints' damping follows their scaled rates)
    a, b = _fed_pair()
    _, ticker = _contest(kit, a, b, ContestConfig())
    work = ticker.S[ticker.I[tables._S_WORK] : ticker.I[tables._S_WORK] + 2]
    booked = ticker.S[ticker.I[tables._S_INTEG] : ticker.I[tables._S_INTEG] + 2]
    assert ticker.drift_shed()[1] > 0.0
    assert booked == pytest.approx(work, rel=1e-9, abs=1e-6)


def _lift(world, data):
    c = world.creatures[0]
    data.xfrc_applied[c.root, 2] = 1.05 * c.mass * 9.81


def test_a_lift_is_no_drift_the_balance_still_catches_it(kit):
    a, b = _fed_pair()
    r, ticker = _contest(kit, a, b, ContestConfig(), on_step=_lift)
    assert r.disqualified[0] == LEAK and r.sim_time <= 1.0
    # the lift's work is in the drift's books (every force) and not in the balance's (honest ones)
    I, S = ticker.I, ticker.S
    lifted = S[I[tables._S_INTEG]] - S[I[tables._S_WORK]]
    assert lifted > 0.5 * ticker.F[I[tables._F_CMASS]]  # J: more than 0.5 J/kg


def test_a_state_changed_outside_the_loop_is_not_drift(kit):
    # an invisible hand speeding the joints up between steps is no integrator error: the
    # projection stops for the phase and the balance catches the leak
    a, b = _fed_pair()

    def leak(world, data):
        c = world.creatures[0]
        data.qvel[c.dofs.start + 6 : c.dofs.stop] *= 1.01

    r, ticker = _contest(kit, a, b, ContestConfig(), on_step=leak)
    assert r.disqualified[0] == LEAK
    assert ticker.S[tables._OUTSIDE] == 1.0


@pytest.mark.parametrize("conserve_momentum", [True, False])
def test_shedding_removes_the_energy_asked_for_and_keeps_both_momenta(kit, conserve_momentum):
    world = kit.flailer()
    kit.in_space(world)
    m, d = world.model, world.data
    guard = dataclasses.replace(GuardConfig(), integrator_drift=1e6, balance_tolerance=1e6)
    ticker = Ticker(m, d, world.creatures, world.brains, world.cube_body, guard, conserve_momentum=conserve_momentum)
    c = world.creatures[0]
    d.qvel[c.dofs.start : c.dofs.start + 6] = (0.5, -0.3, 0.2, 1.0, 0.5, -0.7)  # drifting and tumbling
    ticker.start()
    result, _ = ticker.advance(ACTIVE, 0, 200, final=True)
    assert result & guards.ALL_BITS == 0

    def state():
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        _, kinetic, _ = ticker.energies()
        return kinetic[0], d.subtree_linvel[c.root] * c.mass, d.subtree_angmom[c.root].copy(), d.qvel[c.dofs].copy()

    kinetic0, p0, l0, v0 = state()
    assert kinetic0 > 3.0 * c.mass  # J: it is whipping
    joules = 1.0 * c.mass
    drift.shed(ticker.buf, ticker.I, ticker.F, ticker.S, 0, joules, np.zeros(15))
    kinetic1, p1, l1, v1 = state()  # the velocity stage after it sees these velocities (loop._stages)
    assert kinetic0 - kinetic1 == pytest.approx(joules, rel=1e-9)
    assert ticker.drift_shed()[0] == pytest.approx(joules, rel=1e-9)
    assert np.abs(p0).min() > 0.1 and np.abs(l0).min() > 0.1  # a scaling of every velocity would show
    assert p1 == pytest.approx(p0, rel=1e-9)
    assert l1 == pytest.approx(l0, rel=1e-9)
    scale = v1[6:] / v0[6:]  # every joint slowed by the same factor
    assert scale.min() > 0.7 and scale.max() - scale.min() < 1e-12


def test_a_contest_watched_step_by_step_plays_as_one_unwatched(kit):
    # watching (on_step, recording) splits the loop into calls; only a changed state stops the
    # projection, so the fed creature is not caught and the contest ends the same
    a, b = _fed_pair()
    plain, _ = _contest(kit, a, b, ContestConfig())
    watched, ticker = _contest(kit, a, b, ContestConfig(), on_step=lambda world, data: None)
    assert ticker.S[tables._OUTSIDE] == 0.0
    assert watched == plain
