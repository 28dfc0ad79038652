"""Contest cost against the bare physics: the headline figure (target: whole / mj_step <= 1.15).

For a fixed, seeded set of random creature pairs (viable ones: the check itself is part of a
contest and is timed with it), this prints the wall time per contest and the ratio of a
contest's whole cost (development, viability, build, relaxation, sensors, brains, guards,
scoring) to the time of the bare `mj_step` calls of that same contest.

The bare time is measured by replay. An instrumented run records, for every simulated phase
(each creature's repel and relaxation runs, the contest), a copy of the model and, before
each physics step, the full state with the controls that step applied; each step is then
replayed with a plain `mujoco.mj_step` call from Python from that very state (the cost of
setting the states, timed without stepping, is subtracted), so the replay meets the contest's
own contacts step by step. (Until physics version 13 a phase was replayed from its first state
alone; mj_step has neither the loop's projections nor its activations, so such a replay drifts
onto a trajectory of its own, with other contacts, and times another contest.) The whole cost is timed on separate,
uninstrumented `contest()` calls; both figures are the best of `--repeat` rounds (the machine
is shared).

    python benchmarks/contest.py [--pairs 12] [--seed 0] [--seconds 8] [--repeat 3]
    python benchmarks/contest.py --physics [--pairs 12]   # evidence for benchmarks/PHYSICS.md
    python benchmarks/contest.py --run RUN --evolved-ratio [--pairs 4]   # the ratio on its evolved pairs
    python benchmarks/contest.py --run RUN --pairs 2 --repeat 1 [--passes 3]   # body-seconds per CPU-second
"""

from __future__ import annotations

import argparse
import copy
import math
import time

import mujoco
import numpy as np
from _common import add_delegated, delegate

from bestiary import contest as C
from bestiary import tasks
from bestiary.develop import develop
from bestiary.genome.model import Genome
from bestiary.genome.random import random_genome
from bestiary.world import loop

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def viable_pairs(n: int, seed: int, config: C.ContestConfig) -> list[tuple]:
    rng = np.random.default_rng(seed)
    found: list[Genome] = []
    while len(found) < 2 * n:
        g = random_genome(rng)
        if C.viability(g, config) is None:
            found.append(g)
    return [(found[2 * i], found[2 * i + 1]) for i in range(n)]


class Spy:
    """Records every phase of the simulation: a model copy, and the state before each of its
    physics steps with the controls that step applied."""

    def __init__(self) -> None:
        self.phases: list[dict] = []
        self._advance = loop.Ticker.advance

    def __enter__(self) -> Spy:
        spy = self

        def advance(ticker, mode, step0, n, stop=0, final=False):
            m, d = ticker.model, ticker.data
            if step0 == 0:
                spy.phases.append({"model": copy.copy(m), "states": [], "ctrl": []})
            phase = spy.phases[-1]
            result, done = 0, 0
            for k in range(n):  # one step at a time, to see the state before each
                state = np.zeros(mujoco.mj_stateSize(m, _STATE))
                mujoco.mj_getState(m, d, state, _STATE)
                result, taken = spy._advance(ticker, mode, step0 + k, 1, stop, final and k == n - 1)
                if taken:
                    phase["states"].append(state)
                    phase["ctrl"].append(d.ctrl.copy())
                done += taken
                if result or not taken:
                    return result, done
            if n == 0:
                return spy._advance(ticker, mode, step0, 0, stop, final)
            return result, done

        loop.Ticker.advance = advance
        return self

    def __exit__(self, *exc) -> None:
        loop.Ticker.advance = self._advance


def replay(phase: dict) -> float:
    """Seconds of the bare mj_step calls of a recorded phase: each step replayed by mj_step from
    the very state the loop stepped from, with the controls it applied (so every step meets the
    same contacts as in the contest; the projections and the brains are the loop's, not
    mj_step's). The cost of setting the states, timed without stepping, is subtracted."""
    m = phase["model"]
    d = mujoco.MjData(m)
    states, ctrl = phase["states"], phase["ctrl"]
    step, set_state, u = mujoco.mj_step, mujoco.mj_setState, d.ctrl
    t = time.perf_counter()
    for state, c in zip(states, ctrl):
        set_state(m, d, state, _STATE)
        u[:] = c
        step(m, d)
    total = time.perf_counter() - t
    t = time.perf_counter()
    for state, c in zip(states, ctrl):
        set_state(m, d, state, _STATE)
        u[:] = c
    return total - (time.perf_counter() - t)


def bare_time(a, b, config: C.ContestConfig, repeat: int = 1) -> tuple[float, int, C.ContestResult]:
    """(bare mj_step seconds, steps, result) of one contest, by instrumented run and replay
    (best of `repeat` replays, as the whole cost is the best of `repeat` runs)."""
    with Spy() as spy:
        result = C.run_contest(develop(a), develop(b), config)
    bare = min(sum(replay(p) for p in spy.phases) for _ in range(repeat))
    return bare, sum(len(p["states"]) for p in spy.phases), result


def breakdown(a, b, config: C.ContestConfig, bare_phases: list[float]) -> dict[str, float]:
    """Wall seconds by stage of one contest (uninstrumented apart from timers per stage)."""
    times: dict[str, float] = {}

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                times[name] = times.get(name, 0.0) + time.perf_counter() - t

        return wrapper

    originals = {
        "develop": (C, "develop"),
        "build": (C.World, "of"),
        "score": (type(tasks.get(config.task)), "measure"),  # the task's scoring at the end
        "phases": (loop.Ticker, "advance"),
    }
    saved = {k: getattr(owner, attr) for k, (owner, attr) in originals.items()}
    try:
        for k, (owner, attr) in originals.items():
            setattr(owner, attr, timed(k, saved[k]))
        t = time.perf_counter()
        C.contest(a, b, config)
        times["total"] = time.perf_counter() - t
    finally:
        for k, (owner, attr) in originals.items():
            setattr(owner, attr, saved[k])
    times["bare"] = sum(bare_phases)
    return times


def main() -> None:
    if delegate("--brain", "_brain"):
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_delegated(parser, "--brain", "µs per brain step and ms per development of a seeded 20-part creature")
    parser.add_argument("--pairs", type=int, default=12)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--physics", action="store_true", help="the integrator/timestep study instead")
    parser.add_argument("--run", help="a stored run: also time full contests between its evolved creatures")
    parser.add_argument("--evolved-pairs", type=int, default=20)
    parser.add_argument("--passes", type=int, default=1, help="with --run: play the evolved pairs this many times, "
                        "each pair counting its least CPU")
    parser.add_argument("--evolved-ratio", action="store_true",
                        help="with --run: the whole / mj_step table over --pairs of its evolved pairs (full contests)")
    args = parser.parse_args()
    if args.brain:
        parser.error("--brain: give it as the first argument")
    if args.physics:
        physics_study(args.pairs, args.seed)
        return
    if args.evolved_ratio and not args.run:
        parser.error("--evolved-ratio needs --run")
    if args.run and not args.evolved_ratio:
        body_seconds(args.run, args.evolved_pairs, args.seconds, args.passes)
    if args.evolved_ratio:
        config = C.ContestConfig(seconds=args.seconds, still_seconds=args.seconds)  # never "still": full length
        pairs = evolved_pairs(args.run, args.pairs)
        what = f"evolved creatures of {args.run} (full length)"
    else:
        config = C.ContestConfig(seconds=args.seconds)
        pairs = viable_pairs(args.pairs, args.seed, config)
        what = f"viable random creatures (seed {args.seed})"
    C.contest(*pairs[0], config)  # compile / load the numba caches outside the timings

    print(f"{len(pairs)} contests of {args.seconds:g} s between {what}")
    print(f"{'pair':>4} {'parts':>7} {'ended':>12} {'steps':>6} {'whole ms':>9} {'mj_step ms':>10} {'ratio':>6}")
    whole_sum = bare_sum = 0.0
    worst = None
    for i, (a, b) in enumerate(pairs):
        bare, steps, result = bare_time(a, b, config, args.repeat)
        best = min(_timed(lambda a=a, b=b: C.contest(a, b, config)) for _ in range(args.repeat))  # cold: see _timed
        whole_sum += best
        bare_sum += bare
        parts = f"{len(develop(a).body.parts)}+{len(develop(b).body.parts)}"
        print(f"{i:>4} {parts:>7} {result.ended:>12} {steps:>6} {best * 1e3:>9.1f} {bare * 1e3:>10.1f} {best / bare:>6.3f}")
        if worst is None or best / bare > worst[0]:
            worst = (best / bare, a, b)
    ratio = whole_sum / bare_sum
    print(f"all: {whole_sum / len(pairs) * 1e3:.1f} ms per contest, whole / mj_step = {ratio:.3f} (target <= 1.15)")

    assert worst is not None  # pairs is not empty: pairs[0] ran above
    _, a, b = worst
    with Spy() as spy:
        C.contest(a, b, config)
    bare_phases = [replay(p) for p in spy.phases]
    times = breakdown(a, b, config, bare_phases)
    other = times["total"] - times["phases"] - times.get("develop", 0.0) - times["build"] - times["score"]
    print("where the time of the least favourable contest goes (ms):")
    rows = [
        ("mj_step (bare, replayed)", times["bare"]),
        ("loop around it: sensors, brains, guards", times["phases"] - times["bare"]),
        ("develop", times.get("develop", 0.0)),
        ("build: spec, compile, data, tables", times["build"]),
        ("scoring", times["score"]),
        ("the rest: parking, placement, glue", other),
    ]
    for name, seconds in rows:
        print(f"  {name:<42} {seconds * 1e3:8.2f}")


def evolved_pairs(run_dir: str, n: int, back: int = 0) -> list[tuple]:
    """Up to n pairs of viable evolved creatures of a stored run: generation `back` before its
    last, members of species 0 against those of species 1 (best first), or of one species
    among themselves."""
    from bestiary.evolution.run import open_run

    run = open_run(run_dir)
    last = run.generations - 1 - back
    rows = [r for r in run.individuals(last) if r["viable"]]
    by_species: dict[int, list] = {}
    for r in sorted(rows, key=lambda r: -r["fitness"]):
        by_species.setdefault(r["species"], []).append(run.genome(last, r["species"], r["idx"]))
    groups = list(by_species.values())
    a, b = (groups[0], groups[1]) if len(groups) > 1 else (groups[0][0::2], groups[0][1::2])
    return list(zip(a, b))[:n]


def body_seconds(run_dir: str, n: int, seconds: float, passes: int = 1) -> None:
    """Simulated body-seconds per CPU-second over full contests (no early stop) of evolved
    creatures: the contest's simulated time times the parts of both creatures (creature bodies
    only: not the cube, and not the preparation's repel and relaxation). Two CPU figures: the
    whole contest, preparing both creatures (`contest.contest`), and the contest of creatures
    prepared beforehand (`contest.play`), as a run's evaluator plays them: it prepares a genome
    once per worker and enters it into all its contests. With `passes` > 1 the pairs are played
    that many times over and each pair counts its least CPU (a shared machine's noise is one-sided)."""
    config = C.ContestConfig(seconds=seconds, still_seconds=seconds)  # never "still": full length
    pairs = evolved_pairs(run_dir, n)
    C.contest(*pairs[0], config)  # compile / load caches outside the timing
    ready = [(C.prepare(a, config), C.prepare(b, config)) for a, b in pairs]
    least = [float("inf")] * len(pairs)
    least_play = [float("inf")] * len(pairs)
    simulated = 0.0
    parts = []
    for k in range(passes):
        for i, (a, b) in enumerate(pairs):
            t = time.process_time()
            r = C.contest(a, b, config)
            least[i] = min(least[i], time.process_time() - t)
            t = time.process_time()
            played = C.play(*ready[i], config)
            least_play[i] = min(least_play[i], time.process_time() - t)
            assert played == r, "a prepared contest must play as the whole one"
            if k == 0:
                parts.append(len(develop(a).body.parts) + len(develop(b).body.parts))
                simulated += r.sim_time * parts[-1]  # creature bodies, in the contest
    cpu, cpu_play = sum(least), sum(least_play)
    print(f"{len(pairs)} full {seconds:g} s contests of evolved creatures from {run_dir} "
          f"(parts per contest: median {np.median(parts):.0f}, max {max(parts)}"
          + (f"; each pair's least CPU of {passes} passes" if passes > 1 else "") + "):")
    print(f"  {simulated / cpu:,.0f} simulated creature-body-seconds per CPU-second, contest time only "
          f"({cpu / len(pairs) * 1e3:.0f} ms CPU per contest, preparation included; target >= 1,500; the rapier3d peer: 764)")
    print(f"  {simulated / cpu_play:,.0f} with the creatures prepared beforehand, as a run's evaluator plays them "
          f"({cpu_play / len(pairs) * 1e3:.0f} ms CPU per contest)")


def _timed(fn) -> float:
    """Wall seconds of fn(): the whole cost of a contest, preparing both creatures included
    (contest.contest keeps no preparations)."""
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


# ---------------------------------------------------------------------------------------------
# --physics: the integrator and timestep study behind benchmarks/PHYSICS.md

_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}


def energy_drift(phenotypes, integrator: str, timestep: float, seconds: float = 8.0) -> float:
    """Median over creatures of the largest relative drift of mechanical energy, |E - E0| / E0.

    A conservative setting isolates the integrator: no gravity, ground, contacts, joint limits
    or damping; the creature spins and flails from random joint and root velocities.
    """
    from bestiary.world.scene import solo_spec

    drifts = []
    rng = np.random.default_rng(1)
    for p in phenotypes:
        spec = solo_spec(p, timestep)
        spec.option.integrator = _INTEGRATORS[integrator]
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        for flag in ("mjDSBL_GRAVITY", "mjDSBL_CONTACT", "mjDSBL_LIMIT", "mjDSBL_DAMPER"):
            spec.option.disableflags |= int(getattr(mujoco.mjtDisableBit, flag))
        m = spec.compile()
        d = mujoco.MjData(m)
        d.qvel[3:6] = rng.uniform(-2, 2, 3)
        d.qvel[6:] = rng.uniform(-2, 2, m.nv - 6)
        mujoco.mj_forward(m, d)
        e0 = d.energy.sum()
        worst = 0.0
        for _ in range(round(seconds / timestep)):
            mujoco.mj_step(m, d)
            e = d.energy.sum()
            if not np.isfinite(e):
                worst = np.inf
                break
            worst = max(worst, abs(e - e0) / abs(e0))
        drifts.append(worst)
    return float(np.median(drifts))


def stability(pairs, integrator: str, timestep: float) -> tuple[int, int, float]:
    """(disqualified creatures, contests, mean wall seconds per contest) of full contests."""
    import bestiary.world.build as build

    config = C.ContestConfig(timestep=timestep)
    saved = build.configure

    def configure(spec, dt):
        saved(spec, dt)
        spec.option.integrator = _INTEGRATORS[integrator]

    build.configure = configure
    try:
        bad, t = 0, time.perf_counter()
        for a, b in pairs:
            r = C.contest(a, b, config)
            bad += sum(x is not None and not x.startswith(("too many", "persistent")) for x in r.disqualified)
        return bad, len(pairs), (time.perf_counter() - t) / len(pairs)
    finally:
        build.configure = saved


def saturated(genome, rng):
    """The genome with every effector driven at full strength, in a random direction."""
    import dataclasses

    from bestiary.genome.model import Input, Source

    nodes = tuple(
        dataclasses.replace(node, effectors=tuple(Input(Source.CONSTANT, float(rng.choice([-10.0, 10.0])))
                                                  for _ in node.effectors))  # fmt: skip
        for node in genome.nodes
    )
    return dataclasses.replace(genome, nodes=nodes)


def convergence(pairs, timesteps=(0.0005, 0.001, 0.002, 0.004, 0.008)) -> None:
    """How much contest outcomes move with the timestep: the median over pairs and sides of
    |distance(dt) - distance(0.5 ms)| (m) and of |fitness(dt) - fitness(0.5 ms)|."""
    runs = {dt: [C.contest(a, b, C.ContestConfig(timestep=dt)) for a, b in pairs] for dt in timesteps}
    reference = runs[timesteps[0]]
    print("contest outcomes against dt = 0.5 ms: |change| of final distance (m) and of fitness, median / 90th pct")
    for dt in timesteps[1:]:
        dd, df = [], []
        for r, ref in zip(runs[dt], reference):
            if all(math.isfinite(x) for x in r.distance + ref.distance):
                dd += [abs(x - y) for x, y in zip(r.distance, ref.distance)]
                df += [abs(x - y) for x, y in zip(r.fitness, ref.fitness)]
        print(f"  dt {dt * 1e3:g} ms: distance {np.median(dd):.4f} / {np.percentile(dd, 90):.4f} m, "
              f"fitness {np.median(df):.4f} / {np.percentile(df, 90):.4f}")


def strength_study(seed: int, genomes: int = 600) -> None:
    """Fraction of random creatures' joints whose motor can hold its subtree out horizontally."""
    from bestiary.world import build

    rng = np.random.default_rng(seed)
    ratios: list[float] = []
    for _ in range(genomes):
        p = develop(random_genome(rng))
        if p.body.over_limit:
            continue
        parts = p.body.parts
        mass = np.array([build.DENSITY * np.prod(q.size) for q in parts])
        sub_m, sub_c = mass.copy(), np.array([q.position * w for q, w in zip(parts, mass)])
        for i in range(len(parts) - 1, 0, -1):
            sub_m[parts[i].parent] += sub_m[i]
            sub_c[parts[i].parent] += sub_c[i]
        for i, q in enumerate(parts[1:], start=1):
            if q.dofs:
                anchor = q.position + q.rotation @ q.anchor
                torque = sub_m[i] * build.GRAVITY * np.linalg.norm(sub_c[i] / sub_m[i] - anchor)
                ratios.append(build.strength(parts[q.parent].size, q.size) / build.STRENGTH_PER_AREA / torque)
    r = np.array(ratios)
    print(f"joints of random creatures ({len(r)}) that can hold their subtree out horizontally:")
    for k in (1000, 2000, 3000, 6000, 12000):
        mark = "  <- STRENGTH_PER_AREA" if k == build.STRENGTH_PER_AREA else ""
        print(f"  k = {k:>5} N m/m^2: {(r * k >= 1).mean():6.1%}{mark}")


def limit_study() -> None:
    """How far past its limit a full-strength motor drives a joint (no gravity, free root)."""
    from bestiary.contest import World
    from bestiary.genome.model import FACES, Connection, Genome, Input, JointType, Node, Source

    print("joint limit l = 0.5 rad driven at full strength: overshoot, then steady violation (rad)")
    for name, root, child in (("1 m limb on a 0.3 m root", 0.3, (1.0, 0.1, 0.1)),
                              ("5 cm part on a 0.5 m root", 0.5, (0.05, 0.05, 0.05)),
                              ("0.5 m block on a 0.5 m root", 0.5, (0.5, 0.5, 0.5))):  # fmt: skip
        node = Node(dimensions=child, joint=JointType.REVOLUTE, limits=(0.5,), effectors=(Input(Source.CONSTANT, 10.0),))
        genome = Genome(nodes=(Node(dimensions=(root,) * 3, connections=(Connection(child=1, face=FACES.index("+x")),)), node))
        world = World.of((develop(genome),), C.ContestConfig())
        m, d = world.model, world.data
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        ground = m.geom("ground").id
        m.geom_contype[ground] = m.geom_conaffinity[ground] = 0
        mujoco.mj_forward(m, d)
        q = m.jnt_qposadr[m.actuator_trnid[0, 0]]
        world.ticker.start()
        worst = 0.0
        for i in range(50):
            world.ticker.advance(loop.ACTIVE, 10 * i, 10)
            worst = max(worst, abs(d.qpos[q]) - 0.5)
        print(f"  {name:<28} {worst:6.3f}  {abs(d.qpos[q]) - 0.5:6.3f}")


def physics_study(n: int, seed: int) -> None:
    strength_study(seed)
    limit_study()
    pairs = viable_pairs(n, seed, C.ContestConfig())
    rng = np.random.default_rng(seed)
    pairs += [(saturated(a, rng), saturated(b, rng)) for a, b in pairs]
    creatures = [develop(g) for pair in pairs[: max(2, n // 2)] for g in pair]
    print(f"energy drift of {len(creatures)} free-floating random creatures over 8 s (median of max |dE|/E0)")
    for name in _INTEGRATORS:
        row = [f"{energy_drift(creatures, name, dt):9.2e}" for dt in (0.001, 0.002, 0.004, 0.008)]
        print(f"  {name:<13} dt 1/2/4/8 ms: " + " ".join(row))
    print(f"full 8 s contests of {n} random pairs and the same with every motor saturated: guard trips "
          "(other than viability), and wall time per contest")
    for name in ("Euler", "implicitfast"):
        for dt in (0.001, 0.002, 0.004, 0.008):
            bad, total, wall = stability(pairs, name, dt)
            print(f"  {name:<13} dt {dt * 1e3:g} ms: {bad} disqualified of {2 * total} creatures, {wall * 1e3:7.1f} ms")
    convergence(pairs[:n])


if __name__ == "__main__":
    main()
