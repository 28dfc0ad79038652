"""Contacts that evolution cannot cheat: friction, penetration, tunnelling and cost, by setting.

For today's contact settings ("today": MuJoCo's defaults, what physics versions 1 and 2
used), the settings in use (`bestiary.world.build.CONTACTS`, "chosen") and any candidates given
on the command line, at each timestep asked for (default: 2 ms, the contest default, 4 ms),
this prints (evidence: benchmarks/PHYSICS.md, section 5):

(a) friction. Creep: a 27 kg box (0.3 m cube of density 1000, a one-part creature) resting on
    the ground, pushed horizontally through its centre of mass by k * mu * m * g for `--push`
    seconds; the mean speed over the last 2 s (mm/s), k = 0.3, 0.5, 0.9, 0.99. "ratchet": a
    lopsided zero-mean push (+0.99 mu m g for 0.25 s, -0.33 mu m g for 0.75 s, repeated).
    Skid: a flat box (0.3 x 0.3 x 0.1 m) launched sliding at 2, 5 and 10 m/s: how high it
    hops (mm; MuJoCo's convex contacts turn some sliding into normal motion) and its sliding
    distance over the Coulomb one, v^2 / (2 mu g).
(b) penetration. Press: a 0.1 m part pushed onto the ground and onto the cube's top with
    MOTOR_PRESS = 5000 m/s^2 x its mass (what a motor's armature allows half a metre from its
    joint), depth after 0.3 s (mm). Contests: seeded random viable creatures (`random_genome`,
    viable under today's settings), each driven by `bestiary.genome.drive.oscillating` (every
    motor saturated, a square wave), in full contests; the deepest penetration of any part
    into the ground, the cube and the opponent (and of the cube into the ground), from
    `data.contact.dist` after every step, at any step ("peak": impacts) and held for 50 ms
    ("held": loads); max / median over the contests where nobody was disqualified; and the
    fastest box corner of any part (m/s, an upper bound: |v| + |w| |half diagonal|).
(c) tunnelling: a 5 cm box (a one-part creature) thrown, without gravity, at the cube's face
    (through its centre) and down at the ground at 5 to 100 m/s, square and tilted, from
    starting gaps covering one step of travel; "through" counts the throws whose centre
    crosses the cube's centre plane (or ends under the ground), depth is the deepest
    geometric overlap (mm).
(d) cost of a fixed set of full contests (random viable pairs with their own brains, then the
    same pairs oscillating): solver iterations, constraint rows and contacts per step
    (deterministic proxies), disqualifications, and CPU time relative to the first setting at
    the first timestep, measured interleaved in this one process, best of `--repeat` rounds.

    python benchmarks/honesty.py --contacts                                  # today vs chosen, 2, 3, 4 ms
    python benchmarks/honesty.py --contacts --candidate "stiff: timeconst=0.004 solimp=0.99,0.99,0.001"
    python benchmarks/honesty.py --contacts --sweep --only friction,tunnel    # the levers one by one
    python benchmarks/honesty.py --contacts --pairs 40 --timestep 0.002 0.004 --repeat 3

A candidate is "name: field=value ..." over the fields of `build.Contacts` (tuples comma
separated, booleans true/false); fields not given keep the chosen values. Candidates are
applied by swapping `build.CONTACTS`, which `build.configure`, `build.add_ground` and
`cubes.add_cube` read when a model is built.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import time
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

from bestiary import contest as C
from bestiary.develop import develop
from bestiary.genome.drive import oscillating
from bestiary.genome.model import Genome, Node
from bestiary.genome.random import random_genome
from bestiary.tasks import cube as cubes
from bestiary.world import build
from bestiary.world.scene import PREFIXES, box_corners

TODAY = build.Contacts(timeconst=0.02, dampratio=1.0, solimp=(0.9, 0.95, 0.001), part_timeconst=0.02,
                       part_solimp=(0.9, 0.95, 0.001), impratio=1.0, noslip_iterations=0, cone="elliptic",
                       tolerance=1e-8, iterations=100, speculative=False)
PUSHES = (0.3, 0.5, 0.9, 0.99)
SKIDS = (2.0, 5.0, 10.0)  # m/s
MOTOR_PRESS = 0.5 * build.MAX_JOINT_ACCEL  # m/s^2
SPEEDS = (5.0, 10.0, 20.0, 50.0, 75.0, 100.0)


@contextlib.contextmanager
def using(contacts: build.Contacts) -> Iterator[None]:
    """Models built inside use `contacts` (contest.run_contest prepares every creature afresh, so
    its relaxation sees them too)."""
    saved = build.CONTACTS
    build.CONTACTS = contacts
    try:
        yield
    finally:
        build.CONTACTS = saved


def parse_candidate(text: str) -> tuple[str, build.Contacts]:
    """ "name: field=value ..." -> (name, Contacts); fields not given keep the chosen values."""
    name, _, body = text.partition(":")
    if not body:
        name, body = text, text
    values: dict[str, object] = {}
    kinds = [f.name for f in dataclasses.fields(build.Contacts)]
    for item in body.split():
        key, _, raw = item.partition("=")
        if key not in kinds:
            raise SystemExit(f"candidate {name!r}: unknown field {key!r} (fields: {', '.join(kinds)})")
        default = getattr(build.CONTACTS, key)
        try:
            if isinstance(default, bool):
                values[key] = {"true": True, "false": False}[raw.lower()]
            elif isinstance(default, tuple):
                numbers = tuple(float(x) for x in raw.split(","))
                if len(numbers) != len(default):
                    raise ValueError
                values[key] = numbers
            elif isinstance(default, int):
                values[key] = int(raw)
            elif isinstance(default, float):
                values[key] = float(raw)
            elif raw in build.CONES:
                values[key] = raw
            else:
                raise ValueError
        except (KeyError, ValueError):
            raise SystemExit(f"candidate {name!r}: {key}: {raw!r} is not like {default!r}") from None
    return name.strip(), dataclasses.replace(build.CONTACTS, **values)


def describe(c: build.Contacts) -> str:
    """The fields of `c` that differ from TODAY, short."""
    diff = [f"{f.name}={getattr(c, f.name)}" for f in dataclasses.fields(c) if getattr(c, f.name) != getattr(TODAY, f.name)]
    return " ".join(diff) or "(MuJoCo defaults)"


def box(edge: float) -> Genome:
    return Genome(nodes=(Node(dimensions=(edge, edge, edge)),))


def one_box_world(edge: float, timestep: float) -> C.World:
    """Ground, cube and a one-part creature: a box of `edge` metres (creature "a")."""
    world = C.World.of((develop(box(edge)),), C.ContestConfig(timestep=timestep))
    mujoco.mj_forward(world.model, world.data)
    return world


# ---------------------------------------------------------------------------------------------
# (a) friction


def _lopsided(t: float) -> float:
    return 0.99 if (t % 1.0) < 0.25 else -0.33


def creep(timestep: float, pushes=PUSHES, push_seconds: float = 4.0, window: float = 2.0) -> dict[str, float]:
    """Mean sliding speed (m/s) of a 27 kg box pushed at k of its Coulomb limit, and the ratchet."""
    out = {f"{k:g}": _pushed_box(timestep, lambda t, k=k: k, push_seconds, window) for k in pushes}
    out["ratchet"] = _pushed_box(timestep, _lopsided, push_seconds, window)
    return out


def settled_box(dims: tuple[float, float, float], timestep: float, settle: float) -> C.World:
    """A one-box creature of `dims` metres resting on the ground after `settle` seconds."""
    world = C.World.of((develop(Genome(nodes=(Node(dimensions=dims),))),), C.ContestConfig(timestep=timestep))
    m, d = world.model, world.data
    c = world.creatures[0]
    d.qpos[c.qpos.start : c.qpos.start + 3] = (-2.0, 0.0, 0.5 * dims[2])
    mujoco.mj_forward(m, d)
    for _ in range(round(settle / timestep)):
        mujoco.mj_step(m, d)
    return world


def _pushed_box(timestep: float, push, seconds: float, window: float) -> float:
    world = settled_box((0.3, 0.3, 0.3), timestep, 0.5)
    m, d = world.model, world.data
    c = world.creatures[0]
    limit = c.mass * build.GRAVITY * build.FRICTION
    steps = round(seconds / timestep)
    start = round((seconds - window) / timestep)
    x0 = 0.0
    for i in range(steps):
        if i == start:
            x0 = float(d.xpos[c.root][0])
        d.xfrc_applied[c.root, 0] = -push(i * timestep) * limit  # away from the cube
        mujoco.mj_step(m, d)
    return abs(float(d.xpos[c.root][0]) - x0) / window


def skid(timestep: float, speed: float) -> tuple[float, float]:
    """A flat box (0.3 x 0.3 x 0.1 m) launched sliding at `speed`: (highest hop m, sliding
    distance / v^2 / (2 mu g))."""
    world = settled_box((0.3, 0.3, 0.1), timestep, 0.2)
    m, d = world.model, world.data
    c = world.creatures[0]
    d.qvel[c.dofs.start] = -speed
    x0, z0, hop = float(d.xpos[c.root][0]), float(d.xpos[c.root][2]), 0.0
    for _ in range(round((speed / (build.FRICTION * build.GRAVITY) + 0.5) / timestep)):
        mujoco.mj_step(m, d)
        hop = max(hop, float(d.xpos[c.root][2]) - z0)
    coulomb = speed**2 / (2 * build.FRICTION * build.GRAVITY)
    return hop, abs(float(d.xpos[c.root][0]) - x0) / coulomb


# ---------------------------------------------------------------------------------------------
# (b) penetration under saturated motors


def press(timestep: float, onto: str) -> float:
    """Depth (m) of a 0.1 m part pressed onto the ground or the cube's top with MOTOR_PRESS."""
    world = one_box_world(0.1, timestep)
    m, d = world.model, world.data
    c = world.creatures[0]
    z = 0.05 if onto == "ground" else cubes.CUBE_EDGE + 0.05
    d.qpos[c.qpos.start : c.qpos.start + 3] = (-2.0 if onto == "ground" else 0.0, 0.0, z)
    mujoco.mj_forward(m, d)
    d.xfrc_applied[c.root, 2] = -c.mass * MOTOR_PRESS
    for _ in range(round(0.3 / timestep)):
        mujoco.mj_step(m, d)
    surface = m.geom(onto).id
    mine = [i for i in range(d.ncon) if {int(g) for g in d.contact.geom[i]} == {int(c.geoms[0]), surface}]
    return max([-float(d.contact.dist[i]) for i in mine], default=0.0)


def viable_genomes(n: int, seed: int) -> list[Genome]:
    """The first n seeded random genomes viable under today's settings."""
    rng = np.random.default_rng(seed)
    found: list[Genome] = []
    with using(TODAY):
        while len(found) < n:
            g = random_genome(rng)
            if C.viability(g) is None:
                found.append(g)
    return found


KINDS = ("ground", "cube", "opponent", "cube-ground")


class DepthProbe:
    """on_step callback: per step, the deepest penetration of parts into the ground, the cube
    and the opponent (and of the cube into the ground), and the fastest box corner of any part."""

    def __init__(self) -> None:
        self.model = None
        self.series: list[list[float]] = []  # per step, depth per KINDS
        self.speed = 0.0  # m/s, an upper bound of the fastest corner: |v centre| + |w| |half diagonal|

    def _classes(self, m: mujoco.MjModel) -> None:
        self.model = m
        owner = np.full(m.nbody, -1)
        for b in range(m.nbody):
            for k, prefix in enumerate(PREFIXES):
                if m.body(b).name.startswith(prefix + "/"):
                    owner[b] = k
        self.owner = owner[m.geom_bodyid]  # per geom: creature 0/1, or -1
        self.ground = m.geom("ground").id
        self.cube = m.geom(cubes.CUBE).id
        self.parts = np.flatnonzero(owner >= 0)
        boxes = [m.body_geomadr[b] for b in self.parts]
        self.reach = np.linalg.norm(m.geom_size[boxes], axis=1)
        self.roots = m.body_rootid[self.parts]

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData, step: int) -> None:
        if m is not self.model:
            self._classes(m)
        cvel = d.cvel[self.parts]
        w, v = cvel[:, :3], cvel[:, 3:]
        v = v + np.cross(w, d.xpos[self.parts] - d.subtree_com[self.roots])
        speed = np.linalg.norm(v, axis=1) + np.linalg.norm(w, axis=1) * self.reach
        self.speed = max(self.speed, float(speed.max()))
        depth = [0.0] * len(KINDS)
        n = d.ncon
        if n:
            con = d.contact
            dist, geom, excluded = con.dist[:n], con.geom[:n], con.exclude[:n]
            for i in np.flatnonzero((dist < 0) & (excluded == 0)):
                g1, g2 = geom[i]
                o1, o2 = self.owner[g1], self.owner[g2]
                if o1 >= 0 and o2 >= 0:
                    kind = 2 if o1 != o2 else -1
                elif o1 >= 0 or o2 >= 0:
                    other = g2 if o1 >= 0 else g1
                    kind = 0 if other == self.ground else 1 if other == self.cube else -1
                else:
                    kind = 3
                if kind >= 0:
                    depth[kind] = max(depth[kind], -float(dist[i]))
        self.series.append(depth)

    def deepest(self, held: int = 1) -> np.ndarray:
        """Per KINDS, the deepest penetration (m) held for `held` consecutive steps."""
        x = np.array(self.series).reshape(-1, len(KINDS))
        if len(x) < held:
            return np.zeros(len(KINDS))
        windows = np.lib.stride_tricks.sliding_window_view(x, held, axis=0)
        return windows.min(axis=-1).max(axis=0)


def penetration(genomes: list[Genome], timestep: float, held: float = 0.05) -> dict[str, Any]:
    """Oscillating pairs: per contest the deepest penetrations (m, per KINDS) at any step
    ("peak") and held for `held` seconds, and the fastest corner (m/s), over the contests
    where no creature was disqualified; and the disqualifications."""
    config = C.ContestConfig(timestep=timestep)
    peak, kept, speed, disqualified, out = [], [], [], [], 0
    for a, b in zip(genomes[0::2], genomes[1::2]):
        probe = DepthProbe()
        r = C.run_contest(oscillating(a), oscillating(b), config, on_step=probe)
        if r.ended == "not-viable":
            out += 1
            continue
        disqualified += [x for x in r.disqualified if x]
        if any(r.disqualified):  # a blow-up the guards caught: not a depth an honest creature sees
            continue
        peak.append(probe.deepest())
        kept.append(probe.deepest(round(held / timestep)))
        speed.append(probe.speed)
    return {"peak": np.array(peak), "held": np.array(kept), "speed": np.array(speed),
            "disqualified": disqualified, "not_viable": out}


# ---------------------------------------------------------------------------------------------
# (c) tunnelling


_TILT = (math.cos(0.3), math.sin(0.3) / math.sqrt(2), math.sin(0.3) / math.sqrt(2), 0.0)  # 34 degrees about (1,1,0)


def throw(timestep: float, speed: float, target: str, edge: float = 0.05, phase: float = 0.0,
          tilted: bool = False, seconds: float = 0.25) -> tuple[bool, float]:  # fmt: skip
    """A box of `edge` metres thrown at `speed` m/s at the cube's -x face (through its centre)
    or straight down at the ground. (passed through, deepest overlap m). `phase` in [0, 1)
    sets the starting gap to 2 cm + phase of one step's travel."""
    world = one_box_world(edge, timestep)
    m, d = world.model, world.data
    c = world.creatures[0]
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_GRAVITY  # a straight throw
    reach = edge * math.sqrt(3) / 2 if tilted else edge / 2
    gap = 0.02 + phase * speed * timestep
    cube = m.body(cubes.CUBE).id
    half = cubes.CUBE_EDGE / 2
    if target == "cube":
        pos, vel = (-half - reach - gap, 0.0, half), (speed, 0.0, 0.0)
    else:
        pos, vel = (-2.0, 0.0, reach + gap), (0.0, 0.0, -speed)
    d.qpos[c.qpos.start : c.qpos.start + 3] = pos
    d.qpos[c.qpos.start + 3 : c.qpos.start + 7] = _TILT if tilted else (1.0, 0.0, 0.0, 0.0)
    d.qvel[c.dofs.start : c.dofs.start + 3] = vel
    mujoco.mj_forward(m, d)
    h = np.full(3, edge / 2)
    cube_half = np.full(3, half)
    deepest, through = 0.0, False
    for _ in range(round(seconds / timestep)):
        mujoco.mj_step(m, d)
        p, r = d.xpos[c.root], d.xmat[c.root].reshape(3, 3)
        if target == "cube":
            rc = d.xmat[cube].reshape(3, 3)
            depth = build.box_overlap(p, r, h, d.xpos[cube], rc, cube_half)
            local = rc.T @ (p - d.xpos[cube])
            through = through or local[0] > 0.0
        else:
            corners = box_corners(p[None], d.xmat[c.root][None], h[None])
            depth = max(0.0, -float(corners[..., 2].min()))
            through = p[2] < 0.0  # the centre ends under the ground
        deepest = max(deepest, depth)
        if not np.isfinite(d.qpos).all():
            return True, math.inf
    return through, deepest


def tunnelling(timestep: float, speeds=SPEEDS, phases: int = 4) -> dict[tuple[str, float], tuple[int, int, float]]:
    """{(target, speed): (throws through, throws, deepest overlap m)}."""
    out = {}
    for target in ("cube", "ground"):
        for v in speeds:
            runs = [throw(timestep, v, target, phase=j / phases, tilted=t) for j in range(phases) for t in (False, True)]
            out[(target, v)] = (sum(r[0] for r in runs), len(runs), max(r[1] for r in runs))
    return out


# ---------------------------------------------------------------------------------------------
# (d) cost


class CostProbe:
    """on_step callback: solver iterations, constraint rows and contacts, summed over steps."""

    def __init__(self) -> None:
        self.steps = self.niter = self.nefc = self.ncon = 0

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData, step: int) -> None:
        self.steps += 1
        self.niter += int(d.solver_niter[: max(1, d.nisland)].sum())
        self.nefc += int(d.nefc)
        self.ncon += int(d.ncon)


def cost_pairs(genomes: list[Genome]) -> list[tuple[Genome, Genome]]:
    """Random viable pairs with their own brains, then the same pairs oscillating."""
    pairs = list(zip(genomes[0::2], genomes[1::2]))
    return pairs + [(oscillating(a), oscillating(b)) for a, b in pairs]


def proxies(pairs, timestep: float) -> tuple[float, float, float, list[str]]:
    """(solver iterations, constraint rows, contacts) per contest step over the pairs, and
    the disqualification reasons."""
    config = C.ContestConfig(timestep=timestep)
    probe = CostProbe()
    reasons = []
    for a, b in pairs:
        r = C.run_contest(a, b, config, on_step=probe)
        reasons += [x for x in r.disqualified if x]
    s = max(probe.steps, 1)
    return probe.niter / s, probe.nefc / s, probe.ncon / s, reasons


def wall_times(settings: list[tuple[str, build.Contacts, float]], pairs, repeat: int) -> list[float]:
    """Best-of-`repeat` CPU seconds of all `pairs` per setting (this process), rounds interleaved."""
    best = [math.inf] * len(settings)
    for _ in range(repeat):
        for i, (_, contacts, dt) in enumerate(settings):
            with using(contacts):
                config = C.ContestConfig(timestep=dt)
                t = time.process_time()
                for a, b in pairs:
                    C.contest(a, b, config)
                best[i] = min(best[i], time.process_time() - t)
    return best


# ---------------------------------------------------------------------------------------------


def sweep() -> list[tuple[str, build.Contacts]]:
    """The levers one at a time from today's settings, then variations of the chosen ones."""
    r = dataclasses.replace
    chosen = build.CONTACTS
    return [
        ("tc=10ms", r(TODAY, timeconst=0.01)),
        ("tc=4ms", r(TODAY, timeconst=0.004)),
        ("dmax=.99", r(TODAY, solimp=(0.9, 0.99, 0.001))),
        ("d=.99", r(TODAY, solimp=(0.99, 0.99, 0.001))),
        ("impratio=10", r(TODAY, impratio=10.0)),
        ("noslip=2", r(TODAY, noslip_iterations=2)),
        ("pyramidal", r(TODAY, cone="pyramidal")),
        ("speculative", r(TODAY, speculative=True)),
        ("tc4+d.99", r(TODAY, timeconst=0.004, solimp=(0.99, 0.99, 0.001))),
        ("tc4+d.99 all", r(TODAY, timeconst=0.004, solimp=(0.99, 0.99, 0.001), part_timeconst=0.004,
                           part_solimp=(0.99, 0.99, 0.001))),
        ("chosen+pyr", r(chosen, cone="pyramidal")),
        ("chosen+spec", r(chosen, speculative=True)),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--candidate", action="append", default=[], help='"name: field=value ..." (repeatable)')
    parser.add_argument("--sweep", action="store_true", help="add the levers one by one and some combinations")
    parser.add_argument("--timestep", type=float, nargs="+", default=sorted({0.002, C.ContestConfig().timestep, 0.004}),
                        help="s (default: 2 ms, the contest default, 4 ms)")
    parser.add_argument("--pairs", type=int, default=20, help="contests for penetration and cost")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=2, help="rounds of the wall-time measurement (0: none)")
    parser.add_argument("--push", type=float, default=4.0, help="seconds of push in the creep study")
    parser.add_argument("--only", default="friction,penetration,tunnel,cost")
    args = parser.parse_args()
    only = set(args.only.split(","))
    unknown = only - {"friction", "penetration", "tunnel", "cost"}
    if unknown:
        raise SystemExit(f"--only: {', '.join(sorted(unknown))} not among friction, penetration, tunnel, cost")

    settings = [("today", TODAY), ("chosen", build.CONTACTS)] if build.CONTACTS != TODAY else [("today", TODAY)]
    if args.sweep:
        settings += sweep()
    settings += [parse_candidate(text) for text in args.candidate]
    width = max(len(name) for name, _ in settings)
    print("settings (differences from today's = MuJoCo's defaults):")
    for name, c in settings:
        print(f"  {name:<{width}}  {describe(c)}")

    genomes = viable_genomes(2 * args.pairs, args.seed) if only & {"penetration", "cost"} else []
    for dt in args.timestep:
        print(f"\n=== timestep {dt * 1e3:g} ms ===")
        if "friction" in only:
            print("\n(a) creep of a 27 kg box pushed at k x its Coulomb limit, mm/s (target <= 1 at 0.9); "
                  "a flat box skidding from v: hop mm, distance / Coulomb's")
            print(f"  {'':<{width}}  " + "  ".join(f"{'k=' + format(k, 'g'):>6}" for k in PUSHES) + "  ratchet"
                  + "".join(f"{'skid ' + format(v, 'g'):>16}" for v in SKIDS))
            for name, c in settings:
                with using(c):
                    v = creep(dt, push_seconds=args.push)
                    skids = [skid(dt, s) for s in SKIDS]
                print(f"  {name:<{width}}  " + "  ".join(f"{v[format(k, 'g')] * 1e3:6.2f}" for k in PUSHES)
                      + f"  {v['ratchet'] * 1e3:7.2f}" + "".join(f"{h * 1e3:10.1f} {q:5.2f}" for h, q in skids))
        if "penetration" in only:
            print(f"\n(b) a part pressed with {MOTOR_PRESS:g} m/s^2 x its mass: depth mm (target <= 20)")
            for name, c in settings:
                with using(c):
                    depth = [press(dt, onto) for onto in ("ground", cubes.CUBE)]
                print(f"  {name:<{width}}  onto the ground {depth[0] * 1e3:6.2f}  onto the cube {depth[1] * 1e3:6.2f}")
            print(f"\n    deepest penetration under saturated motors, {args.pairs} oscillating pairs, mm: "
                  "max / median over contests without a disqualification, at any step (peak) and held 50 ms "
                  "(target <= 20); the fastest box corner, m/s, max / median")
            print(f"  {'':<{width}}  " + "".join(f"{kind + ' peak':>17}{'held':>15}" for kind in KINDS)
                  + "   corner m/s  out")
            for name, c in settings:
                with using(c):
                    p = penetration(genomes, dt)
                cells = []
                for k in range(len(KINDS)):
                    for x in (p["peak"][:, k], p["held"][:, k]):
                        cells.append(f"{x.max() * 1e3:6.1f} /{np.median(x) * 1e3:5.1f}")
                out = f"{len(p['disqualified'])} dq, {p['not_viable']} not viable"
                print(f"  {name:<{width}}  " + " ".join(f"{cell:>14}" for cell in cells)
                      + f"  {p['speed'].max():5.1f} /{np.median(p['speed']):5.1f}  {out}")
                for reason in sorted(set(p["disqualified"])):
                    print(f"  {'':<{width}}    {p['disqualified'].count(reason)} x {reason}")
        if "tunnel" in only:
            print("\n(c) a 5 cm box thrown at the cube / the ground: throws through / throws, deepest overlap mm")
            print(f"  {'':<{width}}  " + "  ".join(f"{t + ' ' + format(v, 'g'):>16}" for t in ("cube", "ground")
                                                  for v in SPEEDS))
            for name, c in settings:
                with using(c):
                    tun = tunnelling(dt)
                print(f"  {name:<{width}}  " + "  ".join(f"{f'{n}/{k}':>5} {depth * 1e3:8.1f}mm".rjust(16)
                                                          for (n, k, depth) in tun.values()))
    if "cost" in only:
        pairs = cost_pairs(genomes)
        print(f"\n(d) cost of {len(pairs)} full contests ({len(pairs) // 2} random pairs with their brains, "
              "the same oscillating): per step solver iterations, constraint rows, contacts")
        runs = [(name, c, dt) for dt in args.timestep for name, c in settings]
        for name, c, dt in runs:
            with using(c):
                niter, nefc, ncon, reasons = proxies(pairs, dt)
            print(f"  {dt * 1e3:g} ms {name:<{width}}  iterations {niter:6.2f}  rows {nefc:7.1f}  contacts {ncon:6.1f}"
                  f"  disqualified {len(reasons)}" + "".join(f", {reasons.count(x)} x {x}" for x in sorted(set(reasons))))
        if args.repeat:
            print(f"  wall time (CPU seconds, best of {args.repeat} interleaved rounds), relative to "
                  f"{runs[0][0]} at {runs[0][2] * 1e3:g} ms:")
            times = wall_times(runs, pairs, args.repeat)
            for (name, _, dt), t in zip(runs, times):
                print(f"  {dt * 1e3:g} ms {name:<{width}}  {t:7.2f} s  x{t / times[0]:.2f}")


if __name__ == "__main__":
    main()
