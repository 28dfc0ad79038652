"""Physics honesty audits (issue 7): momentum and energy, in the real contest loop.

1. Momentum: seeded random viable creatures float free (no gravity, no ground) for 8 s, driven
   by their own brains and by saturated square-wave oscillators (`genome.drive.oscillating`):
   the largest change of centre-of-mass velocity (m/s) and of spin (rad/s), and how far the
   centre of mass moved beyond its initial velocity (m), with the loop's momentum projection
   and without it (what MuJoCo's integrator alone does).
2. Energy: full contests of honest creatures (random pairs; evolved pairs of a stored run with
   --run; oscillator-driven random pairs): how many the energy guard disqualifies (false
   positives, by pair index and creature; the passive guard of relaxation apart), the largest
   rise of the energy balance (J/kg) and how much of the integrator's own energy error the
   energy projection took back (world.drift, J/kg per creature); then the same contests with a lift of 1.05 x creature a's
   weight injected at its root: the share caught (disqualified, by whichever guard) within 1 s,
   and the pairs caught later or never.
3. Airborne phases of ordinary contests (gravity, ground, cube; the same random pairs, by
   their brains and by oscillators): every stretch of at least 0.1 s in which a creature touches
   nothing but itself, and over it how far its centre-of-mass velocity strays from what gravity
   gives (m/s) and how far its spin changes (rad/s): of the momenta the loop's projection
   enforces at every step (its reference), and of the state as read after a step, before the
   next step's projection removes that step's integrator error.

    python benchmarks/honesty.py [--creatures 30] [--pairs 40] [--run RUN [RUN ...] [--generations 1]] [--timestep 0.002]
        [--skip-momentum] [--skip-airborne]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from _common import add_delegated, delegate

from bestiary import contest as C
from bestiary.develop import develop
from bestiary.genome.drive import oscillating
from bestiary.genome.model import Genome
from bestiary.genome.random import random_genome
from bestiary.world import guards
from bestiary.world.loop import ACTIVE, Ticker

sys.path.insert(0, str(Path(__file__).parent))


def viable(n: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    out: list[Genome] = []
    while len(out) < n:
        g = random_genome(rng)
        if C.viability(g) is None and develop(g).body.dofs > 0:
            out.append(g)
    return out


def drift(genome, conserve: bool, seconds: float = 8.0) -> tuple[float, float, float]:
    """(CoM velocity change m/s, spin change rad/s, CoM displacement m) of a creature in space
    (inf: a guard stopped it). The constraint audit is off: this measures momentum, and in space
    the soft own contacts and limits of some random creatures do net positive work on them,
    which the audit would stop (section 2 counts it)."""
    config = C.ContestConfig(guard=dataclasses.replace(C.ContestConfig().guard, constraint_tolerance=1e6))
    world = C.World.of((develop(genome),), config)
    m, d = world.model, world.data
    world.park()
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    ground = m.geom("ground").id
    m.geom_contype[ground] = m.geom_conaffinity[ground] = 0
    ticker = Ticker(m, d, world.creatures, world.brains, world.cube_body, config.guard,
                    still_seconds=1e9, conserve_momentum=conserve)  # fmt: skip
    c = world.creatures[0]
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    v0, com0, l0 = d.subtree_linvel[c.root].copy(), d.subtree_com[c.root].copy(), d.subtree_angmom[c.root].copy()
    inertia = guards.inertia(m, d, c)
    ticker.start()
    worst_v = worst_w = 0.0
    steps = round(seconds / m.opt.timestep)
    for k in range(0, steps, 25):
        result, _ = ticker.advance(ACTIVE, k, 25, final=True)
        if result & guards.ALL_BITS:
            return np.inf, np.inf, np.inf  # a guard stopped it
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        worst_v = max(worst_v, float(np.linalg.norm(d.subtree_linvel[c.root] - v0)))
        worst_w = max(worst_w, float(np.linalg.norm(np.linalg.solve(inertia, d.subtree_angmom[c.root] - l0))))
    moved = float(np.linalg.norm(d.subtree_com[c.root] - com0 - v0 * steps * m.opt.timestep))
    return worst_v, worst_w, moved


def momentum(creatures: list) -> None:
    print(f"1. momentum: {len(creatures)} random viable creatures in space, 8 s "
          "(largest CoM velocity change m/s | spin change rad/s | CoM displacement m)")
    for drive in ("brains", "oscillators"):
        genomes = creatures if drive == "brains" else [oscillating(g, seed=i) for i, g in enumerate(creatures)]
        for conserve in (False, True):
            rows = np.array([drift(g, conserve) for g in genomes])
            over = int(((rows[:, 0] > 0.01) | (rows[:, 1] > 0.01)).sum())
            print(f"   {drive:11s} projection {'on ' if conserve else 'off'}: velocity median {np.median(rows[:, 0]):.1e} "
                  f"max {rows[:, 0].max():.1e} | spin max {rows[:, 1].max():.1e} | moved max {rows[:, 2].max():.3f} m"
                  f" | over 1 cm/s or 0.01 rad/s: {over}/{len(rows)}", flush=True)


def _listed(items: list) -> str:
    """A count and what it counts: '2 [3a, 7b]', or '0'."""
    return f"{len(items)} [{', '.join(items)}]" if items else "0"


def energy(sets: dict, config: C.ContestConfig) -> None:
    print(f"2. energy: the balance guard (tolerance {config.guard.balance_tolerance:g} J/kg), timestep {config.timestep * 1e3:g} ms")
    worlds = []
    saved = C.World.of

    def of(phenotypes, cfg, *more):
        worlds.append(saved(phenotypes, cfg, *more))
        return worlds[-1]

    def lift(m, d, step):
        c = worlds[-1].creatures[0]
        d.xfrc_applied[c.root, 2] = 1.05 * c.mass * 9.81

    balance, relaxation = guards.reason(guards.ENERGY_LEAK), guards.reason(guards.PASSIVE_LEAK)
    pumped = guards.reason(guards.PUMPED)
    C.World.of = of
    try:
        for name, pairs in sets.items():
            t = time.perf_counter()
            false, audited, passive, peaks, caught, late, shed = [], [], [], [], [], [], []
            nets, net_peaks = [], []
            how: dict[str, int] = {}
            deepest: list[float] = []  # each contest's deepest transient penetration of a part, m
            for i, (a, b) in enumerate(pairs):
                depth = [0.0]
                r = C.run_contest(a, b, config, on_step=lambda m, d, step, depth=depth: _deepest(m, d, worlds[-1], depth))
                deepest.append(depth[0])
                # the balance guard, and apart from it the passive guard of relaxation (no contest)
                false += [f"{i}{'ab'[k]}" for k, x in enumerate(r.disqualified) if x == balance]
                audited += [f"{i}{'ab'[k]}" for k, x in enumerate(r.disqualified) if x == pumped]
                failed = [f"{i}{'ab'[k]}" for k, x in enumerate(r.disqualified)  # before the contest
                          if x == relaxation or (x or "").startswith(C.OVERLAP)]
                passive += failed
                if failed:
                    continue  # no contest was played: no balance, and no lift to catch
                ticker = worlds[-1].ticker
                peaks.append(ticker.balance_peak())
                masses = [c.mass for c in worlds[-1].creatures]
                net_peaks.append(ticker.pump_peak())
                nets += [float(j) / mass for j, mass in zip(ticker.constraint_work(), masses)]
                shed += [float(j) / mass for j, mass in zip(ticker.drift_shed(), masses)]
                if ticker.changed_outside():
                    raise RuntimeError(f"pair {i}: the state changed outside the loop in an honest contest")
                r = C.run_contest(a, b, config, on_step=lift)
                caught.append(r.sim_time if r.disqualified[0] else np.inf)
                if r.disqualified[0]:
                    how[r.disqualified[0]] = how.get(r.disqualified[0], 0) + 1
                if caught[-1] > 1.0:
                    late.append(f"{i}: {caught[-1]:.2f} s")
            at = np.array(caught)
            print(f"   {name:18s} {len(pairs):4d} contests: honest creatures disqualified by the energy balance "
                  f"{_listed(false)}, by the constraint audit {_listed(audited)} (by the passive guard in relaxation or not "
                  f"viable at this timestep, no contest and no lift {_listed(passive)}); "
                  f"largest balance rise {max(peaks):.3f} J/kg; contacts' and limits' net work on a creature "
                  f"median {np.median(nets):.2f}, max {max(nets):.2f} J/kg, the audit's largest {max(net_peaks):.2f} J/kg "
                  f"(tolerance {config.guard.constraint_tolerance:g}); a part's deepest transient penetration "
                  f"into the ground or the cube median {1e3 * np.median(deepest):.0f}, 99th percentile "
                  f"{1e3 * np.percentile(deepest, 99):.0f}, max {1e3 * max(deepest):.0f} mm; the integrator's energy taken back (world.drift) from "
                  f"{int(np.count_nonzero(shed))} of {len(shed)} creatures, median {np.median(shed):.2f} max {max(shed):.2f} J/kg"
                  f" | lift caught within 1 s: {np.mean(at <= 1.0):.0%} "
                  f"(median {np.median(at):.2f} s, worst {at.max():.2f} s; by {how}; later: {_listed(late)}) "
                  f"[{time.perf_counter() - t:.0f} s]", flush=True)
    finally:
        C.World.of = saved


def _deepest(m: mujoco.MjModel, d: mujoco.MjData, world, depth: list[float]) -> None:
    """After a step: raise depth[0] to the deepest penetration of a creature's part into the
    ground or the cube among the step's contacts (m)."""
    n = d.ncon
    if not n:
        return
    owner = np.full(m.nbody, -1)
    for c in world.creatures:
        owner[c.bodies] = 0
    bodies = m.geom_bodyid[d.contact.geom[:n]]
    mixed = (owner[bodies[:, 0]] >= 0) != (owner[bodies[:, 1]] >= 0)  # a part against the ground or the cube
    live = mixed & (d.contact.exclude[:n] == 0)
    if live.any():
        depth[0] = max(depth[0], float(-d.contact.dist[:n][live].min()))


def airborne(sets: dict, config: C.ContestConfig, shortest: float = 0.1) -> None:
    print(f"3. airborne phases of ordinary contests, stretches of at least {shortest:g} s touching nothing but "
          "itself (CoM velocity off ballistic m/s | spin change rad/s)")
    worlds = []
    saved = C.World.of

    def of(phenotypes, cfg, *more):
        worlds.append(saved(phenotypes, cfg, *more))
        return worlds[-1]

    C.World.of = of
    try:
        for name, pairs in sets.items():
            stretches, seconds = 0, 0.0
            worst_v, worst_w = np.zeros(2), np.zeros(2)  # (as read after a step, the loop's reference)
            for a, b in pairs:
                state: dict[int, tuple] = {}  # creature -> ((step, v, L) first, the same last, inertia) of its stretch

                def watch(m, d, step, state=state):
                    nonlocal stretches, worst_v, worst_w, seconds
                    world = worlds[-1]
                    owner = np.full(m.nbody, -1)
                    for k, c in enumerate(world.creatures):
                        owner[c.bodies] = k
                    n = d.ncon
                    who = owner[m.geom_bodyid[d.contact.geom[:n]]] if n else np.zeros((0, 2), int)
                    live = d.contact.exclude[:n] == 0 if n else np.zeros(0, bool)
                    mujoco.mj_subtreeVel(m, d)
                    for k, c in enumerate(world.creatures):
                        mine = (who[:, 0] == k) | (who[:, 1] == k)
                        touching = bool((mine & ~((who[:, 0] == k) & (who[:, 1] == k)) & live).any())
                        # after step `step`: its contacts are those it was computed with
                        if not touching:
                            p_ref, l_ref = world.ticker.momentum_reference(k)  # the loop's reference momenta
                            p_ref = p_ref / c.mass
                            now = (step, np.concatenate([d.subtree_linvel[c.root], p_ref]),
                                   np.concatenate([d.subtree_angmom[c.root], l_ref]))
                            first = state.get(k, (now, None, None))[0]
                            inertia = state[k][2] if k in state else guards.inertia(m, d, c)
                            state[k] = (first, now, inertia)
                        elif k in state:
                            (s0, v0, l0), (s1, v1, l1), inertia = state.pop(k)
                            span = (s1 - s0) * m.opt.timestep  # from the first airborne step's end to the last's
                            if span >= shortest:
                                stretches += 1
                                seconds += span
                                off = (v1 - v0).reshape(2, 3) - m.opt.gravity * span
                                spin = np.linalg.solve(inertia, (l1 - l0).reshape(2, 3).T).T
                                worst_v = np.maximum(worst_v, np.linalg.norm(off, axis=1))
                                worst_w = np.maximum(worst_w, np.linalg.norm(spin, axis=1))

                C.run_contest(a, b, config, on_step=watch)
            print(f"   {name:18s} {len(pairs):4d} contests: {stretches} airborne stretches ({seconds:.1f} s in all); "
                  f"momentum the loop keeps: velocity off ballistic max {worst_v[1]:.1e} m/s, spin change max "
                  f"{worst_w[1]:.1e} rad/s | the state between a step and the next projection (one step's "
                  f"integrator error): {worst_v[0]:.1e} m/s, {worst_w[0]:.1e} rad/s", flush=True)
    finally:
        C.World.of = saved


def main() -> None:
    if delegate("--contacts", "_contacts"):
        return
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_delegated(parser, "--contacts", "contacts: friction creep, penetration, tunnelling and cost per contact setting")
    parser.add_argument("--creatures", type=int, default=30)
    parser.add_argument("--pairs", type=int, default=40)
    parser.add_argument("--run", nargs="+", default=[], help="stored runs whose last generations supply evolved pairs")
    parser.add_argument("--generations", type=int, default=1,
                        help="with --run: evolved pairs (up to --pairs each) from this many last generations")
    parser.add_argument("--timestep", type=float, default=C.ContestConfig().timestep)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--skip-momentum", action="store_true")
    parser.add_argument("--skip-airborne", action="store_true")
    args = parser.parse_args()
    if args.contacts:
        parser.error("--contacts: give it as the first argument")
    if not args.skip_momentum:
        momentum(viable(args.creatures, args.seed))
    creatures = viable(2 * args.pairs, args.seed + 1)
    pairs = [(creatures[2 * i], creatures[2 * i + 1]) for i in range(args.pairs)]
    sets = {"random": pairs,
            "random, oscillators": [(oscillating(a, seed=1), oscillating(b, seed=2)) for a, b in pairs]}
    if args.run:
        from contest import evolved_pairs

        sets["evolved"] = [p for run in args.run for back in range(args.generations)
                           for p in evolved_pairs(run, args.pairs, back)]
    sets = {name: pairs for name, pairs in sets.items() if pairs}  # --pairs 0: the momentum section alone
    if sets:
        energy(sets, C.ContestConfig(timestep=args.timestep))
    if sets and not args.skip_airborne:
        airborne(sets, C.ContestConfig(timestep=args.timestep))


if __name__ == "__main__":
    main()
