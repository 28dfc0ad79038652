"""New levers on the cost of full contests between evolved creatures (issue 7, item 5).

Each lever is a variant of the world, applied from outside the project's code (a patched
`build.choose_jacobian`, the last world option a spec gets, for world options; a hook after
`World.place` for per-contest changes of the compiled model); the defaults in src/ are untouched. For the same evolved pairs of a stored run
(`contest.evolved_pairs`), full contests (no early stop, both creatures prepared, as
`benchmarks/contest.py --run` times them) are played for every variant, interleaved
(variant order rotated per pair), and CPU time (time.process_time) is summed per round:
each round prints every variant's CPU ratio against the settings in use. A counting pass
(untimed, one step at a time) gives constraint rows, contacts and Newton iterations per step,
the contact census by kind, and whether the result (winner, fitness, final qpos) changes.

    python studies/costlevers.py --run RUN --pairs 8 [--rounds 2] [--levers euler,own-start]
    python studies/costlevers.py --run RUN --pairs 4 --profile   # MuJoCo's timers per stage
    python studies/costlevers.py --run RUN --spread 60,100,140,180 --levers dense,sparse   # by world size

Levers (`LEVERS`): null (patched, changes nothing: the noise floor); euler (mjINT_EULER, joint
damping implicit: the motors have no velocity terms, so the same equations as implicitfast);
prep-nocube (the preparation arenas, one parked creature each, hold no cube: it sat on the ground
with four contacts in every relaxation step); own-start (own-part pairs touching when the contest
starts never collide in it); own-start-gap (they collide only 2 mm deeper than they start);
own-all (no own-part pairs at all, for scale); light10-off / light100-off (own pairs whose two parts both
weigh under 10 g / 100 g never collide: evolved heaps are mostly clusters of centimetre parts); near1-off / near2-off (own pairs one joint apart,
i.e. the clipped proxies, or up to two apart, siblings and grandparents too, never collide: for
scale, what that part of self-collision costs); cube-float (the cube never touches the ground, for
scale: what its ground contacts cost); nomulticcd / nonativeccd / nomidphase (collision flags);
discrete (MuJoCo 4's discrete-time integrator: the constraint solve is the implicit step);
nowarmstart; sleep / sleep1e-2 (MuJoCo's sleeping, for the cube's sleeping steps); prep-dt6,
prep-rest1e-2 (preparation at 6 ms, or a looser rest criterion); euler+prep-nocube; dense /
sparse / auto (the constraint Jacobian's form, forced; the world picks dense up to 128 DOFs since physics
version 12, build.DENSE_MAX_DOFS); cg (the
conjugate-gradient solver instead of Newton).

Results on the v6 full run (2026-12-16): benchmarks/PHYSICS.md, the end of "Cost".
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import gc
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1] / "benchmarks")]

from contest import evolved_pairs  # noqa: E402  (benchmarks/contest.py)

from bestiary import contest as C  # noqa: E402
from bestiary import tasks  # noqa: E402
from bestiary.brain import Brain  # noqa: E402
from bestiary.tasks import cube as cubes  # noqa: E402
from bestiary.world import build  # noqa: E402
from bestiary.world.loop import Ticker  # noqa: E402
from bestiary.world.scene import PREFIXES, solo_spec, trial_spec  # noqa: E402

_OFF = -1e6  # a pair margin no contact can meet: the pair never collides (checked in the census)


@dataclass(frozen=True)
class Lever:
    """A variant of the world: an extra option setter and/or a hook on the placed contest arena."""

    name: str
    option: Callable[[mujoco.MjSpec], None] | None = None
    placed: Callable[[C.World], None] | None = None
    prep_without_cube: bool = False  # the preparation arenas (one creature, parked) hold no cube
    prep_config: Callable[[C.ContestConfig], C.ContestConfig] | None = None  # preparation's own settings


def _disable(bit: str) -> Callable[[mujoco.MjSpec], None]:
    def set_(spec: mujoco.MjSpec) -> None:
        spec.option.disableflags |= int(getattr(mujoco.mjtDisableBit, bit))

    return set_


def _sleep(tolerance: float) -> Callable[[mujoco.MjSpec], None]:
    def set_(spec: mujoco.MjSpec) -> None:
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        spec.option.sleep_tolerance = tolerance

    return set_


def _option(field: str, value: object) -> Callable[[mujoco.MjSpec], None]:
    """Set one of the spec's options (an enum value of mujoco.mjtIntegrator, mjtJacobian, ...)."""

    def set_(spec: mujoco.MjSpec) -> None:
        setattr(spec.option, field, value)

    return set_


_euler = _option("integrator", mujoco.mjtIntegrator.mjINT_EULER)


def owners(m: mujoco.MjModel) -> np.ndarray:
    """Per geom: the creature (0 or 1) whose part it is, or -1 (ground, cube)."""
    out = np.full(m.ngeom, -1)
    for k, prefix in enumerate(PREFIXES):
        for g in range(m.ngeom):
            if m.geom(g).name.startswith(prefix + "/"):
                out[g] = k
    return out


def own_pairs_touching(world: C.World) -> np.ndarray:
    """Ids of the explicit pairs (own parts, clipped proxies) with a contact in the current state."""
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    n = d.ncon
    pairs = {(int(m.pair_geom1[i]), int(m.pair_geom2[i])): i for i in range(m.npair)}
    found = set()
    for g1, g2 in d.contact.geom[:n]:
        key = (int(g1), int(g2)) if (int(g1), int(g2)) in pairs else (int(g2), int(g1))
        if key in pairs:
            found.add(pairs[key])
    return np.array(sorted(found), dtype=int)


def _own_start(world: C.World) -> None:
    ids = own_pairs_touching(world)
    world.model.pair_margin[ids] = _OFF
    mujoco.mj_forward(world.model, world.data)


def _own_all(world: C.World) -> None:
    world.model.pair_margin[:] = _OFF
    mujoco.mj_forward(world.model, world.data)


def _own_start_gap(world: C.World) -> None:
    """Own pairs touching at the start collide only once 2 mm deeper than they start: a negative
    margin of their starting depth + 2 mm (MuJoCo's constraint is then zero at that depth)."""
    m, d = world.model, world.data
    ids = own_pairs_touching(world)
    depth: dict[frozenset, float] = {}
    for c in range(d.ncon):
        g1, g2 = (int(x) for x in d.contact.geom[c])
        depth[frozenset((g1, g2))] = max(depth.get(frozenset((g1, g2)), 0.0), -float(d.contact.dist[c]))
    for i in ids:
        m.pair_margin[i] = -(depth.get(frozenset((int(m.pair_geom1[i]), int(m.pair_geom2[i]))), 0.0) + 0.002)
    mujoco.mj_forward(m, d)


def tree_distance(m: mujoco.MjModel, b1: int, b2: int) -> int:
    """Joints between two bodies of one creature along its tree (1: parent and child; 2: siblings,
    or grandparent and grandchild)."""
    chain = []
    b = b1
    while b:
        chain.append(b)
        b = int(m.body_parentid[b])
    up = {x: k for k, x in enumerate(chain)}
    steps, b = 0, b2
    while b not in up:
        b, steps = int(m.body_parentid[b]), steps + 1
    return steps + up[b]


def _near_off(most: int) -> Callable[[C.World], None]:
    """Own pairs (clipped proxies included) at most `most` joints apart never collide: for scale."""

    def set_(world: C.World) -> None:
        m = world.model
        for i in range(m.npair):
            b1, b2 = int(m.geom_bodyid[m.pair_geom1[i]]), int(m.geom_bodyid[m.pair_geom2[i]])
            if tree_distance(m, b1, b2) <= most:
                m.pair_margin[i] = _OFF
        mujoco.mj_forward(m, world.data)

    return set_


def _light_off(grams: float) -> Callable[[C.World], None]:
    """Own pairs (clipped proxies included) whose two parts both weigh less than `grams` never
    collide: evolved heaps are mostly clusters of centimetre parts (benchmarks/PHYSICS.md)."""

    def set_(world: C.World) -> None:
        m = world.model
        mass = m.body_mass[m.geom_bodyid[m.pair_geom1]], m.body_mass[m.geom_bodyid[m.pair_geom2]]
        m.pair_margin[np.maximum(*mass) < grams / 1000] = _OFF
        mujoco.mj_forward(m, world.data)

    return set_


def _cube_float(world: C.World) -> None:
    """For scale only: the cube floats where it stands (gravity compensated) and never touches
    the ground; creatures still push it."""
    m = world.model
    cube = m.geom(cubes.CUBE).id
    m.body_gravcomp[m.body(cubes.CUBE).id] = 1.0
    m.geom_contype[cube] = 8  # no bit of the ground's conaffinity
    m.geom_conaffinity[cube] = build.CREATURE_BITS[0] | build.CREATURE_BITS[1]
    mujoco.mj_forward(m, world.data)


def _of_without_cube(saved):
    """World.of, except that an arena of one creature (preparation: repel, relaxation) has no cube."""

    def of(cls, phenotypes, config, visual=False):
        if len(phenotypes) != 1:
            return saved(phenotypes, config, visual)
        task = tasks.get(config.task)
        spec = trial_spec(phenotypes, config.timestep, task.scene)  # without the task's cube
        model = spec.compile()
        data = mujoco.MjData(model)
        creatures = (build.index_creature(model, phenotypes[0].body, PREFIXES[0]),)
        brains = (Brain(phenotypes[0].wiring),)
        world = cls(spec, model, data, creatures, phenotypes, -1, None, brains, task)
        world.ticker = Ticker(model, data, creatures, brains, -1, config.guard, still_distance=config.still_distance,
                              still_seconds=config.still_seconds, relax_rest=config.relax_rest,
                              relax_settle=config.relax_settle)  # fmt: skip
        return world

    return classmethod(of)


LEVERS = {
    "base": Lever("base"),
    "null": Lever("null", option=lambda spec: None, placed=lambda world: None),  # patched, changes nothing: the noise
    "prep-nocube": Lever("prep-nocube", prep_without_cube=True),
    "own-start-gap": Lever("own-start-gap", placed=_own_start_gap),
    "prep-dt6": Lever("prep-dt6", prep_config=lambda c: dataclasses.replace(c, timestep=0.006)),
    "prep-rest1e-2": Lever("prep-rest1e-2", prep_config=lambda c: dataclasses.replace(c, relax_rest=1e-2)),
    "nowarmstart": Lever("nowarmstart", option=_disable("mjDSBL_WARMSTART")),
    "sleep": Lever("sleep", option=_sleep(1e-3)),  # measured before (x0.95): here for the cube's sleeping steps
    "sleep1e-2": Lever("sleep1e-2", option=_sleep(1e-2)),
    "cube-float": Lever("cube-float", placed=_cube_float),
    "euler+prep-nocube": Lever("euler+prep-nocube", option=_euler, prep_without_cube=True),
    "euler": Lever("euler", option=_euler),
    "discrete": Lever("discrete", option=_option("integrator", mujoco.mjtIntegrator.mjINT_DISCRETE)),  # MuJoCo 4's: one solve, no qH factorization
    "own-start": Lever("own-start", placed=_own_start),
    "dense": Lever("dense", option=_option("jacobian", mujoco.mjtJacobian.mjJAC_DENSE)),
    "sparse": Lever("sparse", option=_option("jacobian", mujoco.mjtJacobian.mjJAC_SPARSE)),
    "auto": Lever("auto", option=_option("jacobian", mujoco.mjtJacobian.mjJAC_AUTO)),  # MuJoCo's rule (dense below 60 DOFs): physics v11
    "cg": Lever("cg", option=_option("solver", mujoco.mjtSolver.mjSOL_CG)),
    "own-all": Lever("own-all", placed=_own_all),
    "light10-off": Lever("light10-off", placed=_light_off(10.0)),
    "light100-off": Lever("light100-off", placed=_light_off(100.0)),
    "near1-off": Lever("near1-off", placed=_near_off(1)),
    "near2-off": Lever("near2-off", placed=_near_off(2)),
    "nomulticcd": Lever("nomulticcd", option=_disable("mjDSBL_MULTICCD")),
    "nonativeccd": Lever("nonativeccd", option=_disable("mjDSBL_NATIVECCD")),
    "nomidphase": Lever("nomidphase", option=_disable("mjDSBL_MIDPHASE")),
}


@contextlib.contextmanager
def applied(lever: Lever, keep: list | None = None) -> Iterator[None]:
    """The lever in force (and, with `keep`, the contest's arena appended to it after the contest)."""
    saved_choose, saved_place, saved_contest = build.choose_jacobian, C.World.place, C._contest
    saved_of = C.World.__dict__["of"]
    saved_prepare = C.prepare

    def choose_jacobian(spec):  # the last option the world sets (trial_spec, solo_spec): then the lever's
        saved_choose(spec)
        lever.option(spec)

    def place(self, seed=None):
        saved_place(self, seed)
        if len(self.creatures) == 2:
            lever.placed(self)

    def contest_(world, *args):
        out = saved_contest(world, *args)
        keep.append(world)
        return out

    if lever.option:
        build.choose_jacobian = choose_jacobian
    if lever.placed:
        C.World.place = place
    if keep is not None:
        C._contest = contest_
    if lever.prep_without_cube:
        C.World.of = _of_without_cube(C.World.of)
    if lever.prep_config:
        C.prepare = lambda creature, config: saved_prepare(creature, lever.prep_config(config))
    try:
        yield
    finally:
        build.choose_jacobian, C.World.place, C._contest = saved_choose, saved_place, saved_contest
        C.World.of, C.prepare = saved_of, saved_prepare


def play(a, b, config: C.ContestConfig, lever: Lever, on_step=None) -> tuple[C.ContestResult, np.ndarray | None]:
    """One full contest, both creatures prepared under the lever: (result, final qpos)."""
    keep: list = []
    with applied(lever, keep):
        r = C.run_contest(a, b, config, on_step=on_step)
    return r, (keep[0].data.qpos.copy() if keep else None)


def winner(r: C.ContestResult) -> int:
    return int(np.sign(r.fitness[0] - r.fitness[1]))


# ---------------------------------------------------------------------------------------------
# Counting pass


@dataclass
class Census:
    steps: int = 0
    nefc: int = 0
    ncon: int = 0
    niter: int = 0
    jnnz: int = 0  # nonzeros of the constraint Jacobian (a row's length: the DOFs between its two bodies)
    rows: dict = field(default_factory=dict)  # kind -> constraint rows (summed over steps)
    contacts: dict = field(default_factory=dict)  # kind -> contacts
    apart: dict = field(default_factory=dict)  # own contacts by joints between their bodies (3: three or more)
    pair_contacts: list = field(default_factory=list)  # contacts per touching geom pair, per step
    persistent: int = 0  # own contacts whose geom pair already touched at the start
    start_pairs: int = 0
    own_pairs: int = 0
    asleep: int = 0  # steps with some body asleep (only the cube may sleep: creatures are actuated)
    depth0: list = field(default_factory=list)  # their starting overlaps, m
    deeper: list = field(default_factory=list)  # per pair touching at the start: deepest overlap - starting overlap, m

    def add(self, other: Census) -> None:
        for k in ("steps", "nefc", "ncon", "niter", "jnnz", "persistent", "start_pairs", "own_pairs", "asleep"):
            setattr(self, k, getattr(self, k) + getattr(other, k))
        for mine, theirs in ((self.rows, other.rows), (self.contacts, other.contacts), (self.apart, other.apart)):
            for k, v in theirs.items():
                mine[k] = mine.get(k, 0) + v
        self.pair_contacts += other.pair_contacts
        self.deeper += other.deeper
        self.depth0 += other.depth0


_CONTACT_ROWS = (int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS), int(mujoco.mjtConstraint.mjCNSTR_CONTACT_PYRAMIDAL),
                 int(mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC))  # fmt: skip
_LIMIT = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT)


def census(a, b, config: C.ContestConfig, lever: Lever) -> tuple[Census, C.ContestResult, np.ndarray | None]:
    """Counts per step of one full contest under the lever (one step at a time, untimed)."""
    cs = Census()
    state: dict = {}

    def kinds(m):
        owner = owners(m)  # -1 world static, 0/1 creature, 2 cube
        owner[m.geom(cubes.CUBE).id] = 2
        state["proxy"] = {g for g in range(m.ngeom) if "/clip" in m.geom(g).name}
        return owner

    def start(world: C.World) -> None:
        state["owner"] = kinds(world.model)
        touching = own_pairs_touching(world)
        m = world.model
        state["start"] = {frozenset((int(m.pair_geom1[i]), int(m.pair_geom2[i]))) for i in touching}
        cs.start_pairs += len(touching)
        cs.own_pairs += m.npair
        state["geoms"] = [(int(m.pair_geom1[i]), int(m.pair_geom2[i])) for i in touching]
        state["depth0"] = [overlap(m, world.data, g) for g in state["geoms"]]
        state["deepest"] = list(state["depth0"])
        if lever.placed:
            lever.placed(world)

    def kind(o1: int, o2: int) -> str:
        s = sorted((o1, o2))
        if s[0] == -1:
            return "ground-cube" if s[1] == 2 else "ground-creature"
        if s[1] == 2:
            return "cube-creature"
        return "own" if s[0] == s[1] else "opponent"

    def on_step(m, d, step):
        if step % 10 == 0:  # how deep the pairs that touched at the start overlap now
            for k, g in enumerate(state["geoms"]):
                state["deepest"][k] = max(state["deepest"][k], overlap(m, d, g))
        owner = state["owner"]
        n = d.ncon
        cs.steps += 1
        cs.nefc += d.nefc
        cs.ncon += n
        cs.niter += int(d.solver_niter[0])
        if mujoco.mj_isSparse(m):
            cs.jnnz += int(d.efc_J_rownnz[: d.nefc].sum())
        else:  # dense rows: count the nonzeros themselves
            cs.jnnz += int(np.count_nonzero(d.efc_J[: d.nefc * m.nv]))
        cs.asleep += int(d.nbody_awake < m.nbody)
        geoms = d.contact.geom[:n]
        proxy = state["proxy"]
        ck = [kind(owner[g1], owner[g2]) + ("-proxy" if g1 in proxy or g2 in proxy else "") for g1, g2 in geoms]
        per_pair: dict = {}
        for (g1, g2), k in zip(geoms, ck):
            cs.contacts[k] = cs.contacts.get(k, 0) + 1
            key = frozenset((int(g1), int(g2)))
            per_pair[key] = per_pair.get(key, 0) + 1
            if k.startswith("own"):
                cs.persistent += key in state["start"]
                far = min(3, tree_distance(m, int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])))
                cs.apart[far] = cs.apart.get(far, 0) + 1
        for key, v in per_pair.items():
            g = sorted(key)
            types = "-".join(sorted(mujoco.mjtGeom(int(m.geom_type[x])).name[7:].lower() for x in g))
            cs.pair_contacts.append((types, v))
        types, ids = d.efc_type[: d.nefc], d.efc_id[: d.nefc]
        for t, i in zip(types, ids):
            k = ck[i] if t in _CONTACT_ROWS else ("limit" if t == _LIMIT else f"other{t}")
            cs.rows[k] = cs.rows.get(k, 0) + 1

    lever2 = dataclasses.replace(lever, placed=start)
    r, q = play(a, b, config, lever2, on_step=on_step)
    cs.deeper += [x - y for x, y in zip(state["deepest"], state["depth0"])]
    cs.depth0 += state["depth0"]
    return cs, r, q


def overlap(m: mujoco.MjModel, d: mujoco.MjData, geoms: tuple[int, int]) -> float:
    """Penetration depth of two box geoms now, m (separating axes, `build.box_overlap`)."""
    g1, g2 = geoms
    return build.box_overlap(d.geom_xpos[g1], d.geom_xmat[g1].reshape(3, 3), m.geom_size[g1],
                             d.geom_xpos[g2], d.geom_xmat[g2].reshape(3, 3), m.geom_size[g2])  # fmt: skip


# ---------------------------------------------------------------------------------------------


def timed_rounds(pairs, config, levers: list[Lever], rounds: int) -> None:
    print(f"CPU per variant, interleaved over {len(pairs)} pairs (order rotated per pair); ratio against base")
    names = [lv.name for lv in levers]
    print(f"{'round':>5} " + " ".join(f"{n:>12}" for n in names))
    all_ratios: dict[str, list[float]] = {n: [] for n in names}
    for rnd in range(rounds):
        cpu = dict.fromkeys(names, 0.0)
        body = dict.fromkeys(names, 0.0)
        for i, (a, b) in enumerate(pairs):
            k = (i + rnd) % len(levers)
            for lv in levers[k:] + levers[:k]:
                gc.collect()  # the previous variant's garbage is not this one's cost
                t = time.process_time()
                r, _ = play(a, b, config, lv)
                cpu[lv.name] += time.process_time() - t
                body[lv.name] += r.cost * config.timestep
        ratios = {n: cpu[n] / cpu["base"] for n in names}
        for n in names:
            all_ratios[n].append(ratios[n])
        print(f"{rnd:>5} " + " ".join(f"{ratios[n]:>12.3f}" for n in names) + f"   (base {cpu['base'] / len(pairs) * 1e3:.0f} ms/contest)")
        print("      body-s/CPU-s: " + " ".join(f"{n} {body[n] / cpu[n]:,.0f}" for n in names))
    print("all rounds: " + ", ".join(f"{n} " + "/".join(f"{x:.3f}" for x in all_ratios[n]) for n in names if n != "base"))


def counts(pairs, config, levers: list[Lever]) -> None:
    print("counting pass (per step, summed over the contest phase of all pairs):")
    base_results = []
    for lv in levers:
        total = Census()
        same_winner = identical = 0
        qdiff, fdiff = [], []
        flips: list[str] = []
        for i, (a, b) in enumerate(pairs):
            cs, r, q = census(a, b, config, lv)
            total.add(cs)
            if lv.name == "base":
                plain, q0 = play(a, b, config, lv)  # the uninstrumented run must be the same
                if q is None or q0 is None or not np.array_equal(q, q0):
                    print(f"  warning: pair {i}: the counting run differs from the plain run")
                base_results.append((r, q))
            r0, q0 = base_results[i]
            same_winner += winner(r) == winner(r0)
            if winner(r) != winner(r0):
                flips.append(f"{i}: ({r0.fitness[0]:.3f}, {r0.fitness[1]:.3f}) -> ({r.fitness[0]:.3f}, {r.fitness[1]:.3f})")
            fdiff += [abs(x - y) for x, y in zip(r.fitness, r0.fitness)]
            if q is not None and q0 is not None and q.shape == q0.shape:
                identical += bool(np.array_equal(q, q0))
                qdiff.append(float(np.abs(q - q0).max()))
            else:
                qdiff.append(np.inf)
        s = max(total.steps, 1)
        rows = ", ".join(f"{k} {v / s:.1f}" for k, v in sorted(total.rows.items()))
        cons = ", ".join(f"{k} {v / s:.1f}" for k, v in sorted(total.contacts.items()))
        print(f"  {lv.name}: nefc {total.nefc / s:.1f} (Jacobian nonzeros {total.jnnz / s:.0f}), ncon {total.ncon / s:.1f}, "
              f"Newton iterations {total.niter / s:.2f}"
              f" per step; steps with the cube asleep {total.asleep / s:.0%}; same winner {same_winner}/{len(pairs)}, final qpos identical {identical}/{len(pairs)},"
              f" max |dqpos| median {np.median(qdiff):.3g}, |dfitness| median {np.median(fdiff):.3g} max {max(fdiff):.3g}")
        if total.deeper:
            deeper = np.array(total.deeper)
            print(f"    pairs touching at the start: overlap beyond the starting one, median {np.median(deeper) * 1e3:.1f} mm, "
                  f"90th pct {np.percentile(deeper, 90) * 1e3:.1f} mm, max {deeper.max() * 1e3:.1f} mm "
                  f"(starting overlap median {np.median(total.depth0) * 1e3:.1f} mm)")
        if flips:
            print(f"    winner changes, fitness base -> lever: {'; '.join(flips)}")
        print(f"    rows by kind per step: {rows}")
        print(f"    contacts by kind per step: {cons}")
        own = sum(total.apart.values())
        if own:
            apart = ", ".join(f"{k}{'+' if k == 3 else ''} {v / own:.0%}" for k, v in sorted(total.apart.items()))
            print(f"    own contacts by joints between their two parts: {apart}")
        if lv.name == "base":
            own = total.contacts.get("own", 0) + total.contacts.get("own-proxy", 0)
            print(f"    own-part pairs: {total.own_pairs} (all pairs), {total.start_pairs} touching at the start; "
                  f"{total.persistent / max(own, 1):.0%} of own contacts are on pairs that touched at the start")
            by: dict = {}
            for types, v in total.pair_contacts:
                by.setdefault(types, []).append(v)
            for types, vs in sorted(by.items()):
                vs = np.array(vs)
                hist = np.bincount(vs)
                print(f"    contacts per touching {types} pair: mean {vs.mean():.2f}, max {vs.max()}, "
                      f"histogram {dict((j, int(c)) for j, c in enumerate(hist) if c)}")


def profile(pairs, config) -> None:
    """MuJoCo's timers per stage, over the contest phases replayed with plain mj_step calls."""
    import contest as bench

    mujoco.set_mjcb_time(time.perf_counter)
    totals = np.zeros(int(mujoco.mjtTimer.mjNTIMER))
    try:
        for a, b in pairs:
            with bench.Spy() as spy:
                C.run_contest(a, b, config, on_step=lambda m, d, s: spy.phases[-1]["ctrl"].append(d.ctrl.copy()))
            phase = spy.phases[-1]  # the contest
            m = phase["model"]
            d = mujoco.MjData(m)
            mujoco.mj_setState(m, d, phase["state"], bench._STATE)
            for u in phase["ctrl"]:
                d.ctrl[:] = u
                mujoco.mj_step(m, d)
            totals += np.array([d.timer[i].duration for i in range(len(totals))])
    finally:
        mujoco.set_mjcb_time(None)
    step = totals[int(mujoco.mjtTimer.mjTIMER_STEP)]
    print(f"MuJoCo timers over {len(pairs)} contests (replayed; fractions of mjTIMER_STEP):")
    print(f"  (mj_step: {step / len(pairs) * 1e3:.0f} ms per contest, callback overhead included)")
    for name, t in mujoco.mjtTimer.__members__.items():
        if name not in ("mjNTIMER", "mjTIMER_STEP"):
            print(f"  {name[8:]:<16} {totals[int(t)] / step:6.1%}")


def split(pairs, config) -> None:
    """CPU of a whole contest against its two preparations (repel, relaxation) alone."""
    import contest as bench

    whole = prep = bare = 0.0
    costs = [0, 0]
    relax_steps: list[int] = []
    for a, b in pairs:
        t = time.process_time()
        r = C.contest(a, b, config)
        whole += time.process_time() - t
        t = time.process_time()
        ready = [C.prepare(g, config) for g in (a, b)]
        prep += time.process_time() - t
        bare += bench.bare_time(a, b, config)[0]  # every phase replayed with plain mj_step calls
        costs[0] += sum(x.cost for x in ready)
        costs[1] += r.cost
        relax_steps += [x.cost // (len(x.phenotype.body.parts) + 1) - round(config.repel_seconds / config.timestep)
                        for x in ready]
    print(f"bare mj_step calls (replayed, wall time) are {bare / whole:.0%} of a whole contest's CPU")
    print(f"preparation (repel + relaxation of both, cube included) is {prep / whole:.0%} of a whole contest's CPU "
          f"and {costs[0] / costs[1]:.0%} of its body-steps ({whole / len(pairs) * 1e3:.0f} ms per contest); relaxation "
          f"steps per creature: median {np.median(relax_steps):.0f}, max {max(relax_steps)} "
          f"(cap {round(config.relax_seconds / config.timestep)})")


def distinct_pairs(run: str, n: int, back: int) -> list[tuple]:
    """Up to n evolved pairs (contest.evolved_pairs), without repeats: a population holds many
    copies of one creature (genomes that differ only where development does not look), and a
    repeated pair would count one contest several times."""
    from bestiary.develop import develop

    def physical(g) -> tuple[str, str]:  # the MuJoCo model and the brain, without names of genes
        p = develop(g)
        return solo_spec(p, 0.003).to_xml(), repr(p.wiring)

    seen, out = set(), []
    for a, b in evolved_pairs(run, 30 * n, back):
        key = (physical(a), physical(b))
        if key not in seen:
            seen.add(key)
            out.append((a, b))
    return out[:n]


_CUBE_DOFS = 6  # its free joint


def creature_dofs(genome) -> int:
    """A creature's degrees of freedom in the world: its root's 6 and one per hinge."""
    from bestiary.develop import develop

    return 6 + develop(genome).body.dofs


def world_dofs(a, b) -> int:
    """Degrees of freedom of a contest's world: the cube's and both creatures'."""
    return _CUBE_DOFS + creature_dofs(a) + creature_dofs(b)


def spread_pairs(run: str, sizes: list[int], generations: int = 40) -> list[tuple]:
    """For each world size in `sizes` (DOFs), the pair of viable genomes from the run's last
    `generations` (every third) whose world is nearest that size: to see how a lever's cost
    depends on size, beyond the sizes one generation holds."""
    from bestiary.evolution.run import open_run

    stored = open_run(run)
    by_dofs: dict[int, object] = {}
    for g in range(max(0, stored.generations - generations), stored.generations, 3):
        for r in stored.individuals(g):
            if r["viable"]:
                genome = stored.genome(g, r["species"], r["idx"])
                by_dofs.setdefault(creature_dofs(genome), genome)
    dofs = sorted(by_dofs)
    out = []
    for size in sizes:
        _, x, y = min((abs(_CUBE_DOFS + x + y - size), x, y) for x in dofs for y in dofs if x >= y)
        out.append((by_dofs[x], by_dofs[y]))
    return out


def per_pair(pairs, config, levers: list[Lever], rounds: int) -> None:
    """Each pair's world size and each lever's CPU ratio against base, interleaved, summed over rounds."""
    print(f"CPU per pair, {rounds} rounds interleaved (order alternating); ratio against base")
    print(f"{'DOFs':>5} {'base ms':>8} " + " ".join(f"{lv.name:>12}" for lv in levers[1:]))
    for a, b in pairs:
        cpu = dict.fromkeys([lv.name for lv in levers], 0.0)
        for rnd in range(rounds):
            for lv in levers if rnd % 2 == 0 else levers[::-1]:
                gc.collect()
                t = time.process_time()
                play(a, b, config, lv)
                cpu[lv.name] += time.process_time() - t
        print(f"{world_dofs(a, b):>5} {cpu['base'] / rounds * 1e3:>8.0f} "
              + " ".join(f"{cpu[lv.name] / cpu['base']:>12.3f}" for lv in levers[1:]), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="a stored run (copied to a temporary directory first)")
    parser.add_argument("--pairs", type=int, default=8)
    parser.add_argument("--back", type=int, default=0, help="generations before the last")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--levers", default="euler,own-start,own-all")
    parser.add_argument("--no-timing", action="store_true")
    parser.add_argument("--no-counts", action="store_true")
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--spread", help="world sizes in DOFs (e.g. 60,100,140): one pair each from the run's "
                        "last 40 generations, timed pair by pair instead")
    args = parser.parse_args()
    unknown = [x for x in args.levers.split(",") if x not in LEVERS]
    if unknown:
        parser.error(f"--levers: unknown {unknown[0]!r}; known: {', '.join(LEVERS)}")
    with tempfile.TemporaryDirectory() as tmp:  # the stored run stays untouched
        copy = Path(tmp) / "run"
        shutil.copytree(args.run, copy)
        if args.spread:
            pairs = spread_pairs(str(copy), [int(x) for x in args.spread.split(",")])
        else:
            pairs = distinct_pairs(str(copy), args.pairs, args.back)
    config = C.ContestConfig(seconds=args.seconds, still_seconds=args.seconds)  # full length, as contest.py --run
    levers = [LEVERS["base"]] + [LEVERS[x] for x in args.levers.split(",") if x != "base"]
    C.contest(*pairs[0], config)  # compile / load caches outside the timing
    if args.spread:
        print(f"{len(pairs)} evolved pairs of {args.run} spread over world sizes, full {args.seconds:g} s contests")
        per_pair(pairs, config, levers, args.rounds)
        return
    print(f"{len(pairs)} distinct evolved pairs of {args.run} (generation last-{args.back}), full {args.seconds:g} s contests")
    if args.profile:
        profile(pairs, config)
        split(pairs, config)
    if not args.no_counts:
        counts(pairs, config, levers)
    if not args.no_timing:
        timed_rounds(pairs, config, levers, args.rounds)


if __name__ == "__main__":
    main()
